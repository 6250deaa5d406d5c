//! Closed-form 2×2 transfer functions of the linearized elastic-joint model (docs/model.md §4).
//!
//! With Z_l = M s² + (D_l+D_ml) s + K, Z_m = B s² + (D_m+D_ml) s + K, E = D_ml s + K
//! (Z_m, E diagonal) and P = Z_m Z_l − E²: G_q = P⁻¹ E K_r (from the link row Z_l Q = E Θ
//! and the motor row Z_m Θ − E Q = K_r τ_m), G_θ = Z_m⁻¹ (K_r + E G_q). The configuration
//! enters through m₁₁, m₁₂, m₂₂ only; they are parameters here, the table constants numbers.

use crate::sym::{Id, Pool};
use flexjoint_model::Transmission;

/// A polynomial in s, descending powers, coefficients in a pool.
pub type Poly = Vec<Id>;

fn trim(p: &Pool, mut a: Poly) -> Poly {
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

/// a / d for a numeric divisor d (descending); the remainder coefficients are returned too.
pub fn pdiv_numeric(p: &mut Pool, a: &Poly, d: &[f64]) -> (Poly, Poly) {
    let mut r = a.clone();
    let dn = d.len() - 1;
    if r.len() <= dn {
        return (vec![p.zero()], r);
    }
    let mut q = vec![p.zero(); r.len() - dn];
    for k in 0..q.len() {
        let c = p.scale(r[k], 1.0 / d[0]);
        q[k] = c;
        for (j, dj) in d.iter().enumerate() {
            let t = p.scale(c, *dj);
            r[k + j] = p.sub(r[k + j], t);
        }
    }
    let rem = r[r.len() - dn..].to_vec();
    (q, rem)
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
    /// Parameters m₁₁, m₁₂, m₂₂ (ids of `Symbol::Param`).
    pub params: [u32; 3],
    pub q: TransferForm,
    pub theta: TransferForm,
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
    #[error("G_theta[{}][{}]: the division by z_m left a remainder {remainder:?} (relative {relative:e})", entry.0, entry.1)]
    InexactDivision {
        entry: (usize, usize),
        remainder: Vec<f64>,
        relative: f64,
    },
    #[error("a coefficient of the closed form overflows f64 (±∞ or NaN)")]
    NonFinite,
}

impl PairTransfer {
    /// Derives the closed form for two joints with transmissions `t`.
    pub fn derive(t: [&Transmission; 2]) -> Result<Self, TransferError> {
        let mut p = Pool::new();
        p.expand_limit = 1 << 16; // polynomials in three symbols: expand to normal form
        let m11 = p.param("m11");
        let m12 = p.param("m12");
        let m22 = p.param("m22");
        let params = [0, 1, 2];
        let b: Vec<f64> = t.iter().map(|t| t.reflected_rotor_inertia()).collect();
        let k: Vec<f64> = t.iter().map(|t| t.stiffness).collect();
        let dml: Vec<f64> = t.iter().map(|t| t.transmission_damping).collect();
        let dl: Vec<f64> = t.iter().map(|t| t.link_damping).collect();
        let dm: Vec<f64> = t.iter().map(|t| t.reflected_motor_damping()).collect();
        let kr: Vec<f64> = t.iter().map(|t| t.gear_ratio).collect();
        let zero = p.zero();
        let mlink = [[m11, m12], [m12, m22]];
        let mut zl: Vec<Vec<Poly>> = vec![vec![Vec::new(); 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                zl[i][j] = if i == j {
                    let c1 = p.constant(dl[i] + dml[i]);
                    let c0 = p.constant(k[i]);
                    vec![mlink[i][j], c1, c0]
                } else {
                    vec![mlink[i][j], zero, zero]
                };
            }
        }
        let zm: Vec<[f64; 3]> = (0..2).map(|i| [b[i], dm[i] + dml[i], k[i]]).collect();
        let e: Vec<[f64; 2]> = (0..2).map(|i| [dml[i], k[i]]).collect();
        let mut pm: Vec<Vec<Poly>> = vec![vec![Vec::new(); 2]; 2];
        for i in 0..2 {
            let zmi = constant_poly(&mut p, &zm[i]);
            for j in 0..2 {
                let mut v = pmul(&mut p, &zmi, &zl[i][j]);
                if i == j {
                    let ei = constant_poly(&mut p, &e[i]);
                    let e2 = pmul(&mut p, &ei, &ei);
                    let ne2 = pscale(&mut p, &e2, -1.0);
                    v = padd(&mut p, &v, &ne2);
                }
                pm[i][j] = v;
            }
        }
        let a = pmul(&mut p, &pm[0][0], &pm[1][1]);
        let bb = pmul(&mut p, &pm[0][1], &pm[1][0]);
        let nbb = pscale(&mut p, &bb, -1.0);
        let det = padd(&mut p, &a, &nbb);
        // adj(P) E K_r.
        let ek: Vec<Poly> = (0..2)
            .map(|j| constant_poly(&mut p, &[e[j][0] * kr[j], e[j][1] * kr[j]]))
            .collect();
        let adj = [
            [pm[1][1].clone(), pscale(&mut p, &pm[0][1], -1.0)],
            [pscale(&mut p, &pm[1][0], -1.0), pm[0][0].clone()],
        ];
        let mut nq: [[Poly; 2]; 2] = Default::default();
        for i in 0..2 {
            for j in 0..2 {
                nq[i][j] = pmul(&mut p, &adj[i][j], &ek[j]);
            }
        }
        // θ: (K_r δ_ij det + e_i N_q,ij) / z_m,i, exact division (z_m,i are not poles).
        let mut nth: [[Poly; 2]; 2] = Default::default();
        for i in 0..2 {
            let ei = constant_poly(&mut p, &e[i]);
            for j in 0..2 {
                let en = pmul(&mut p, &ei, &nq[i][j]);
                let mut v = en.clone();
                let mut parts = vec![en];
                if i == j {
                    let kd = pscale(&mut p, &det, kr[i]);
                    v = padd(&mut p, &v, &kd);
                    parts.push(kd);
                }
                let (quot, rem) = pdiv_numeric(&mut p, &v, &zm[i]);
                check_zero(&p, &rem, &parts, params).map_err(|(remainder, relative)| {
                    TransferError::InexactDivision {
                        entry: (i, j),
                        remainder,
                        relative,
                    }
                })?;
                nth[i][j] = zero_roundoff(&mut p, quot, params);
            }
        }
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
        })
    }
}

/// The remainder of an exact division must vanish, to the round-off of the summands of
/// the dividend (K_r det P and E N_q, whose coefficients cancel heavily): checked at
/// sample values of the m's. A failure gives the remainder and its relative size.
fn check_zero(p: &Pool, rem: &Poly, parts: &[Poly], params: [u32; 3]) -> Result<(), (Vec<f64>, f64)> {
    for sample in [[2.3, 0.4, 0.38], [0.9, -0.2, 0.7], [5.0, 1.5, 1.1]] {
        let env = |s: crate::sym::Symbol| match s {
            crate::sym::Symbol::Param(k) => params.iter().position(|&x| x == k).map_or(f64::NAN, |i| sample[i]),
            _ => f64::NAN,
        };
        let vals = p.eval(rem, &env);
        let scale = parts
            .iter()
            .flat_map(|q| p.eval(q, &env))
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = vals.iter().fold(0.0f64, |m, v| m.max(v.abs())) / scale;
        // Measured on the built-in robots: at most 5e-10 (scara4's ball screw, K = 2e6 N/m).
        if worst > 1e-7 {
            return Err((vals, worst));
        }
    }
    Ok(())
}

/// Trailing coefficients of a quotient (the powers of s the algebra predicts, such as θ's
/// factor s) that vanish to round-off, 1e-10 of the quotient's largest coefficient, at three
/// generic points of (m₁₁, m₁₂, m₂₂) are exact zeros lost to floating point: a polynomial
/// in the m's that small at generic points is taken as identically zero.
fn zero_roundoff(p: &mut Pool, poly: Poly, params: [u32; 3]) -> Poly {
    let samples = [[2.3, 0.4, 0.38], [0.9, -0.2, 0.7], [5.0, 1.5, 1.1]];
    let vals: Vec<Vec<f64>> = samples
        .iter()
        .map(|sample| {
            let env = |s: crate::sym::Symbol| match s {
                crate::sym::Symbol::Param(q) => params.iter().position(|&x| x == q).map_or(f64::NAN, |i| sample[i]),
                _ => f64::NAN,
            };
            p.eval(&poly, &env)
        })
        .collect();
    let mut out = poly.clone();
    for k in (1..poly.len()).rev() {
        let negligible = vals.iter().all(|v| {
            let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            v[k].abs() <= 1e-10 * scale
        });
        if !negligible {
            break;
        }
        out[k] = p.zero();
    }
    out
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
