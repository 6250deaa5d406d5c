//! Closed-form 2×2 transfer functions of the linearized elastic-joint model (docs/model.md §4).
//!
//! With Z_l = M s² + (D_l+D_ml) s + K, Z_m = B s² + (D_m+D_ml) s + K, E = D_ml s + K
//! (Z_m, E diagonal), S = Z_l + K_g and P = Z_m S − E²: G_q = P⁻¹ E K_r (from the link row
//! S Q = E Θ and the motor row Z_m Θ − E Q = K_r τ_m), G_θ = (Z_m − E S⁻¹ E)⁻¹ K_r. The
//! configuration enters through m₁₁, m₁₂, m₂₂ and, where gravity loads the pair, the gravity
//! stiffness k_g,11, k_g,12, k_g,22; they are parameters here, the table constants numbers.

use crate::sym::{Id, Pool};
use flexjoint_model::Transmission;

/// A polynomial in s, descending powers, coefficients in a pool.
pub type Poly = Vec<Id>;

pub fn trim(p: &Pool, mut a: Poly) -> Poly {
    while a.len() > 1 && p.is_zero(a[0]) {
        a.remove(0);
    }
    a
}

pub fn padd(p: &mut Pool, a: &Poly, b: &Poly) -> Poly {
    let n = a.len().max(b.len());
    let get = |v: &Poly, k: usize| {
        if k + v.len() >= n {
            Some(v[k + v.len() - n])
        } else {
            None
        }
    };
    let out = (0..n)
        .map(|k| match (get(a, k), get(b, k)) {
            (Some(x), Some(y)) => p.add(x, y),
            (Some(x), None) | (None, Some(x)) => x,
            (None, None) => p.zero(),
        })
        .collect();
    trim(p, out)
}

pub fn pscale(p: &mut Pool, a: &Poly, k: f64) -> Poly {
    let out = a.iter().map(|&x| p.scale(x, k)).collect();
    trim(p, out)
}

pub fn pmul(p: &mut Pool, a: &Poly, b: &Poly) -> Poly {
    let mut out = vec![p.zero(); a.len() + b.len() - 1];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            let m = p.mul(x, y);
            out[i + j] = p.add(out[i + j], m);
        }
    }
    trim(p, out)
}

fn constant_poly(p: &mut Pool, c: &[f64]) -> Poly {
    let out = c.iter().map(|&x| p.constant(x)).collect();
    trim(p, out)
}

/// Number of trailing coefficients that are exactly zero (the power of s that divides a).
pub fn s_power(p: &Pool, a: &Poly) -> usize {
    a.iter()
        .rev()
        .take_while(|&&x| p.is_zero(x))
        .count()
        .min(a.len().saturating_sub(1))
}

fn drop_s(a: &Poly, k: usize) -> Poly {
    a[..a.len() - k].to_vec()
}

/// The closed form of one output (q or θ): G_ij = num[i][j] / den, den monic.
#[derive(Debug, Clone)]
pub struct TransferForm {
    pub den: Poly,
    /// Padded to one length (leading zeros).
    pub num: [[Poly; 2]; 2],
}

impl TransferForm {
    /// Coefficients flat, as the generated coefficient functions return them:
    /// [den; num₁₁; num₁₂; num₂₁; num₂₂], with the lengths of den and of each numerator.
    pub fn flat(&self) -> (Vec<Id>, usize, usize) {
        let mut roots: Vec<Id> = self.den.clone();
        for row in &self.num {
            for num in row {
                roots.extend(num.iter().copied());
            }
        }
        (roots, self.den.len(), self.num[0][0].len())
    }
}

/// Both outputs of the pair, and the ratios the decouplers need.
#[derive(Debug, Clone)]
pub struct PairTransfer {
    pub pool: Pool,
    /// Parameters (ids of `Symbol::Param`): m₁₁, m₁₂, m₂₂, then, for a pair that gravity
    /// loads, k_g,11, k_g,12, k_g,22 (the pair's block of ∂g/∂q).
    pub params: Vec<u32>,
    pub q: TransferForm,
    pub theta: TransferForm,
    /// G_q's numerators before the common power of s and det P's leading coefficient are
    /// divided out, adj(P) E K_r: the ratios of the decouplers take them as they are.
    pub q_numerators: [[Poly; 2]; 2],
}

fn pad(p: &Pool, mut a: Poly, len: usize) -> Poly {
    while a.len() < len {
        a.insert(0, p.zero());
    }
    a
}

/// Why a pair's closed form could not be derived.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransferError {
    #[error("a coefficient of the closed form overflows f64 (±∞ or NaN)")]
    NonFinite,
}

/// Whether gravity loads a pair: the pair's block of ∂g/∂q (the outputs of the lowered
/// `gravity_stiffness` of an `n`-joint robot, row-major) is not identically zero. The one
/// rule by which the generator and the run-time backend choose the pair's form.
pub fn gravity_loads_pair(gravity_stiffness: &[crate::lower::Leaf], n: usize, i: usize, j: usize) -> bool {
    let zero = |r: usize, c: usize| matches!(gravity_stiffness.get(r * n + c), Some(crate::lower::Leaf::Const(x)) if *x == 0.0);
    !(zero(i, i) && zero(i, j) && zero(j, j))
}

impl PairTransfer {
    /// Derives the closed form for two joints with transmissions `t`; with `gravity`, the
    /// link impedance gains the pair's gravity stiffness as three more parameters.
    pub fn derive(t: [&Transmission; 2], gravity: bool) -> Result<Self, TransferError> {
        let mut p = Pool::new();
        p.expand_limit = 1 << 16; // polynomials in three (six) symbols: expand to normal form
        let mut params = Vec::new();
        let mut param = |p: &mut Pool, name: &str| {
            params.push(params.len() as u32);
            p.param(name)
        };
        let m11 = param(&mut p, "m11");
        let m12 = param(&mut p, "m12");
        let m22 = param(&mut p, "m22");
        let zero = p.zero();
        let kg = if gravity {
            let kg11 = param(&mut p, "kg11");
            let kg12 = param(&mut p, "kg12");
            let kg22 = param(&mut p, "kg22");
            [[kg11, kg12], [kg12, kg22]]
        } else {
            [[zero; 2]; 2]
        };
        let b: Vec<f64> = t.iter().map(|t| t.reflected_rotor_inertia()).collect();
        let k: Vec<f64> = t.iter().map(|t| t.stiffness).collect();
        let dml: Vec<f64> = t.iter().map(|t| t.transmission_damping).collect();
        let dl: Vec<f64> = t.iter().map(|t| t.link_damping).collect();
        let dm: Vec<f64> = t.iter().map(|t| t.reflected_motor_damping()).collect();
        let kr: Vec<f64> = t.iter().map(|t| t.gear_ratio).collect();
        let mlink = [[m11, m12], [m12, m22]];
        // S = Z_l + K_g: M s² + (D_l + D_ml) s + K + K_g.
        let mut zl: Vec<Vec<Poly>> = vec![vec![Vec::new(); 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                let (c1, c0) = if i == j {
                    let k0 = p.constant(k[i]);
                    (p.constant(dl[i] + dml[i]), p.add(k0, kg[i][j]))
                } else {
                    (zero, kg[i][j])
                };
                zl[i][j] = trim(&p, vec![mlink[i][j], c1, c0]);
            }
        }
        let zm: Vec<Poly> = (0..2)
            .map(|i| constant_poly(&mut p, &[b[i], dm[i] + dml[i], k[i]]))
            .collect();
        let e: Vec<Poly> = (0..2).map(|i| constant_poly(&mut p, &[dml[i], k[i]])).collect();
        let e2: Vec<Poly> = (0..2).map(|i| pmul(&mut p, &e[i], &e[i])).collect();
        // P = Z_m S − E².
        let mut pm: Vec<Vec<Poly>> = vec![vec![Vec::new(); 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                let mut v = pmul(&mut p, &zm[i], &zl[i][j]);
                if i == j {
                    let ne2 = pscale(&mut p, &e2[i], -1.0);
                    v = padd(&mut p, &v, &ne2);
                }
                pm[i][j] = v;
            }
        }
        let det = det2(&mut p, &pm);
        // G_q = adj(P) E K_r / det P.
        let ek: Vec<Poly> = (0..2).map(|j| pscale(&mut p, &e[j], kr[j])).collect();
        let adj_p = adj2(&mut p, &pm);
        let nq: [[Poly; 2]; 2] = std::array::from_fn(|i| std::array::from_fn(|j| pmul(&mut p, &adj_p[i][j], &ek[j])));
        // G_θ = (Z_m − E S⁻¹ E)⁻¹ K_r = adj(R) K_r / det P with R = det S · Z_m − E adj(S) E
        // (det R = det S · det P): no division, so a factor s that the algebra predicts is
        // an exact zero of the normal form, not round-off of a quotient.
        let det_s = det2(&mut p, &zl);
        let adj_s = adj2(&mut p, &zl);
        let mut r: Vec<Vec<Poly>> = vec![vec![Vec::new(); 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                let ee = pmul(&mut p, &e[i], &e[j]);
                let eae = pmul(&mut p, &ee, &adj_s[i][j]);
                let neae = pscale(&mut p, &eae, -1.0);
                r[i][j] = if i == j {
                    let dz = pmul(&mut p, &det_s, &zm[i]);
                    padd(&mut p, &dz, &neae)
                } else {
                    neae
                };
            }
        }
        let adj_r = adj2(&mut p, &r);
        let nth: [[Poly; 2]; 2] = std::array::from_fn(|i| std::array::from_fn(|j| pscale(&mut p, &adj_r[i][j], kr[j])));
        let q_numerators = nq.clone();
        let q = finish(&mut p, det.clone(), nq);
        let theta = finish(&mut p, det, nth);
        if p.non_finite() {
            return Err(TransferError::NonFinite);
        }
        Ok(PairTransfer {
            pool: p,
            params,
            q,
            theta,
            q_numerators,
        })
    }
}

/// det of a 2×2 polynomial matrix.
fn det2(p: &mut Pool, a: &[Vec<Poly>]) -> Poly {
    let d = pmul(p, &a[0][0], &a[1][1]);
    let o = pmul(p, &a[0][1], &a[1][0]);
    let no = pscale(p, &o, -1.0);
    padd(p, &d, &no)
}

/// The adjugate of a 2×2 polynomial matrix.
fn adj2(p: &mut Pool, a: &[Vec<Poly>]) -> [[Poly; 2]; 2] {
    [
        [a[1][1].clone(), pscale(p, &a[0][1], -1.0)],
        [pscale(p, &a[1][0], -1.0), a[0][0].clone()],
    ]
}

/// Cancels the common power of s, makes the denominator monic, pads numerators.
fn finish(p: &mut Pool, den: Poly, num: [[Poly; 2]; 2]) -> TransferForm {
    let mut k = s_power(p, &den);
    for row in &num {
        for n in row {
            if n.iter().any(|x| !p.is_zero(*x)) {
                k = k.min(s_power(p, n));
            }
        }
    }
    let den = drop_s(&den, k);
    let lead = den[0];
    let inv = p.prod_of(vec![(lead, -1)], 1.0);
    let monic = |p: &mut Pool, a: &Poly| -> Poly { a.iter().map(|&x| p.mul(x, inv)).collect() };
    let den_m: Poly = std::iter::once(p.one())
        .chain(den[1..].iter().map(|&x| p.mul(x, inv)))
        .collect();
    let mut out: [[Poly; 2]; 2] = Default::default();
    let mut len = 1;
    for (i, row) in num.iter().enumerate() {
        for (j, n) in row.iter().enumerate() {
            let n = if n.len() > k { drop_s(n, k) } else { vec![p.zero()] };
            let m = monic(p, &n);
            out[i][j] = trim(p, m);
            len = len.max(out[i][j].len());
        }
    }
    for row in out.iter_mut() {
        for n in row.iter_mut() {
            *n = pad(p, std::mem::take(n), len);
        }
    }
    TransferForm { den: den_m, num: out }
}
