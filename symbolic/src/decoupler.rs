//! Closed forms of a pair's dynamic decouplers along q (docs/decouplers.md): every entry is
//! a ratio of products of G_q's numerators, so it is a rational function of the same
//! parameters (m_ii, m_ij, m_jj and the gravity stiffness) as the transfer matrix. Each is
//! cancelled and split as a realization takes it, D + c(s)/a(s) with a monic.

use crate::sym::{Id, Pool};
use crate::transfer::{PairTransfer, Poly, padd, pmul, pscale, s_power, trim};
use flexjoint_dynamics::{DecouplerStructure, SimplifiedVariant};

/// The largest robot whose decouplers get closed forms (6 structures for each of its
/// N(N−1)/2 pairs: every 6- and 7-axis arm); above it the LPV refresh re-designs from the
/// transfer closed form (the same decoupler to round-off). Measured on the 12-joint synthetic
/// arm: with them 132.6 k generated lines and 5.0 s to generate, without 69.0 k and 2.2 s.
pub const LPV_CLOSED_FORM_MAX_JOINTS: usize = 7;

/// One entry D + c(s)/a(s): a₁…aₙ, c₁…cₙ and D as expressions.
#[derive(Debug, Clone)]
pub struct FractionForm {
    pub den: Vec<Id>,
    pub num: Vec<Id>,
    pub feedthrough: Id,
}

/// A decoupler's four entries (the inverted structure: its ratios d₁₂, d₂₁ off the diagonal
/// and 1 on it).
#[derive(Debug, Clone)]
pub struct DecouplerForm {
    pub structure: DecouplerStructure,
    pub entries: [[FractionForm; 2]; 2],
}

impl DecouplerForm {
    /// The expressions flat, entry by entry in row order, each [a₁…aₙ, c₁…cₙ, D]; with
    /// each entry's order n.
    pub fn flat(&self) -> (Vec<Id>, [[usize; 2]; 2]) {
        let mut roots = Vec::new();
        for row in &self.entries {
            for e in row {
                roots.extend(e.den.iter().chain(&e.num).copied());
                roots.push(e.feedthrough);
            }
        }
        (roots, self.entries.clone().map(|r| r.map(|e| e.den.len())))
    }
}

/// Why a structure has no closed form for a pair.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecouplerFormError {
    #[error("entry D{}{} divides by a numerator of G that is identically zero", .entry.0 + 1, .entry.1 + 1)]
    ZeroDivisor { entry: (usize, usize) },
    #[error("entry D{}{} is improper (more zeros than poles)", .entry.0 + 1, .entry.1 + 1)]
    Improper { entry: (usize, usize) },
    #[error("a coefficient of the closed form overflows f64 (±∞ or NaN)")]
    NonFinite,
}

/// num/den with the common power of s cancelled, den made monic and the feedthrough split.
fn fraction(p: &mut Pool, num: &Poly, den: &Poly, entry: (usize, usize)) -> Result<FractionForm, DecouplerFormError> {
    let zero = |p: &Pool, a: &Poly| a.iter().all(|x| p.is_zero(*x));
    if zero(p, den) {
        return Err(DecouplerFormError::ZeroDivisor { entry });
    }
    if zero(p, num) {
        return Ok(FractionForm {
            den: Vec::new(),
            num: Vec::new(),
            feedthrough: p.zero(),
        });
    }
    let (num, den) = (trim(p, num.clone()), trim(p, den.clone()));
    let k = s_power(p, &num).min(s_power(p, &den));
    let (num, den) = (&num[..num.len() - k], &den[..den.len() - k]);
    if num.len() > den.len() {
        return Err(DecouplerFormError::Improper { entry });
    }
    let n = den.len() - 1;
    let inv = p.prod_of(vec![(den[0], -1)], 1.0);
    let a: Vec<Id> = den[1..].iter().map(|&x| p.mul(x, inv)).collect();
    let mut b = vec![p.zero(); n + 1 - num.len()];
    b.extend_from_slice(num);
    let d = p.mul(b[0], inv);
    let c = (0..n)
        .map(|k| {
            let bk = p.mul(b[k + 1], inv);
            let da = p.mul(d, a[k]);
            p.sub(bk, da)
        })
        .collect();
    Ok(FractionForm {
        den: a,
        num: c,
        feedthrough: d,
    })
}

/// The closed form of `structure` for the pair, in `pt`'s pool (from its G_q numerators
/// adj(P) E K_r; the common factors they share with the normalized G_q cancel in each ratio).
pub fn derive(pt: &mut PairTransfer, structure: DecouplerStructure) -> Result<DecouplerForm, DecouplerFormError> {
    let n = pt.q_numerators.clone();
    let p = &mut pt.pool;
    let unit = |p: &mut Pool| FractionForm {
        den: Vec::new(),
        num: Vec::new(),
        feedthrough: p.one(),
    };
    // −n_ab / n_cd as the entry `at`.
    let neg_ratio = |p: &mut Pool, a: (usize, usize), c: (usize, usize), at| {
        let num = pscale(p, &n[a.0][a.1], -1.0);
        fraction(p, &num, &n[c.0][c.1], at)
    };
    let entries = match structure {
        DecouplerStructure::Ideal => {
            let d = pmul(p, &n[0][0], &n[1][1]);
            let o = pmul(p, &n[0][1], &n[1][0]);
            let no = pscale(p, &o, -1.0);
            let delta = padd(p, &d, &no);
            let n12 = pmul(p, &n[0][1], &n[1][1]);
            let n21 = pmul(p, &n[1][0], &n[0][0]);
            let (n12, n21) = (pscale(p, &n12, -1.0), pscale(p, &n21, -1.0));
            let diag = fraction(p, &d, &delta, (0, 0))?;
            [
                [diag.clone(), fraction(p, &n12, &delta, (0, 1))?],
                [fraction(p, &n21, &delta, (1, 0))?, diag],
            ]
        }
        DecouplerStructure::Simplified(v) => {
            let (r12_11, r21_22, r22_21, r11_12) = ((0, 1), (1, 0), (1, 1), (0, 0));
            let ratio = |p: &mut Pool, which: (usize, usize), at| match which {
                (0, 1) => neg_ratio(p, (0, 1), (0, 0), at),
                (1, 0) => neg_ratio(p, (1, 0), (1, 1), at),
                (1, 1) => neg_ratio(p, (1, 1), (1, 0), at),
                _ => neg_ratio(p, (0, 0), (0, 1), at),
            };
            match v {
                SimplifiedVariant::V1 => [
                    [unit(p), ratio(p, r12_11, (0, 1))?],
                    [ratio(p, r21_22, (1, 0))?, unit(p)],
                ],
                SimplifiedVariant::V2 => [
                    [ratio(p, r22_21, (0, 0))?, unit(p)],
                    [unit(p), ratio(p, r11_12, (1, 1))?],
                ],
                SimplifiedVariant::V3 => [
                    [ratio(p, r22_21, (0, 0))?, ratio(p, r12_11, (0, 1))?],
                    [unit(p), unit(p)],
                ],
                SimplifiedVariant::V4 => [
                    [unit(p), unit(p)],
                    [ratio(p, r21_22, (1, 0))?, ratio(p, r11_12, (1, 1))?],
                ],
            }
        }
        DecouplerStructure::Inverted => {
            let d12 = fraction(p, &n[0][1], &n[0][0], (0, 1))?;
            let d21 = fraction(p, &n[1][0], &n[1][1], (1, 0))?;
            [[unit(p), d12], [d21, unit(p)]]
        }
    };
    if p.non_finite() {
        return Err(DecouplerFormError::NonFinite);
    }
    Ok(DecouplerForm { structure, entries })
}
