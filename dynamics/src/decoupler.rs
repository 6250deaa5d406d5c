//! The closed-form coefficients of the dynamic decouplers of a joint pair along q (the LPV
//! decouplers of docs/decouplers.md), as the generated code returns them.

use crate::TRANSFER_CAPACITY;

/// The variants of the simplified decoupler (docs/decouplers.md): every one makes G D diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimplifiedVariant {
    /// [[1, −G₁₂/G₁₁], [−G₂₁/G₂₂, 1]] (4.41).
    V1,
    /// [[−G₂₂/G₂₁, 1], [1, −G₁₁/G₁₂]].
    V2,
    /// [[−G₂₂/G₂₁, −G₁₂/G₁₁], [1, 1]].
    V3,
    /// [[1, 1], [−G₂₁/G₂₂, −G₁₁/G₁₂]].
    V4,
}

/// A decoupler whose entries are rational functions of s built from G_q's numerators
/// alone, so that they have closed forms in q.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DecouplerStructure {
    /// (4.36): D = G⁻¹ diag(G₁₁, G₂₂).
    Ideal,
    /// (4.41) and its corrected variants.
    Simplified(SimplifiedVariant),
    /// (4.58)–(4.61): the loop u₁ = c₁ − (G₁₂/G₁₁) u₂, u₂ = c₂ − (G₂₁/G₂₂) u₁.
    Inverted,
}

impl DecouplerStructure {
    /// Every structure, in the order the generator emits them.
    pub const ALL: [DecouplerStructure; 6] = [
        DecouplerStructure::Ideal,
        DecouplerStructure::Simplified(SimplifiedVariant::V1),
        DecouplerStructure::Simplified(SimplifiedVariant::V2),
        DecouplerStructure::Simplified(SimplifiedVariant::V3),
        DecouplerStructure::Simplified(SimplifiedVariant::V4),
        DecouplerStructure::Inverted,
    ];

    /// The name on the command line and in generated function names.
    pub fn name(self) -> &'static str {
        match self {
            DecouplerStructure::Ideal => "ideal",
            DecouplerStructure::Simplified(SimplifiedVariant::V1) => "simplified",
            DecouplerStructure::Simplified(SimplifiedVariant::V2) => "simplified2",
            DecouplerStructure::Simplified(SimplifiedVariant::V3) => "simplified3",
            DecouplerStructure::Simplified(SimplifiedVariant::V4) => "simplified4",
            DecouplerStructure::Inverted => "inverted",
        }
    }
}

/// A proper rational function of s in the form a controllable-canonical realization takes:
/// D + c(s)/a(s) with a(s) = sⁿ + a₁sⁿ⁻¹ + … + aₙ monic and c(s) = c₁sⁿ⁻¹ + … + cₙ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProperFraction {
    /// n.
    pub order: usize,
    /// a₁…aₙ (the first `order` entries).
    pub den: [f64; TRANSFER_CAPACITY],
    /// c₁…cₙ (the first `order` entries).
    pub num: [f64; TRANSFER_CAPACITY],
    /// D, the value at s → ∞.
    pub feedthrough: f64,
}

impl ProperFraction {
    /// The constant `d`.
    #[inline]
    pub const fn constant(d: f64) -> Self {
        ProperFraction {
            order: 0,
            den: [0.0; TRANSFER_CAPACITY],
            num: [0.0; TRANSFER_CAPACITY],
            feedthrough: d,
        }
    }

    /// From a₁…aₙ, c₁…cₙ and D (`den` and `num` of one length n ≤ [`TRANSFER_CAPACITY`];
    /// longer inputs are cut to the capacity, a shorter `num` is padded with zeros).
    #[inline]
    pub fn new(den: &[f64], num: &[f64], feedthrough: f64) -> Self {
        let mut f = ProperFraction::constant(feedthrough);
        f.order = den.len().min(TRANSFER_CAPACITY);
        for (o, v) in f.den.iter_mut().zip(den) {
            *o = *v;
        }
        for (o, v) in f.num.iter_mut().zip(num) {
            *o = *v;
        }
        f.cancel_common_s();
        f
    }

    /// [`ProperFraction::new`] with n = K known where it is called (the generated closed
    /// forms): the copies unroll into stores.
    #[inline(always)]
    pub fn from_arrays<const K: usize>(den: [f64; K], num: [f64; K], feedthrough: f64) -> Self {
        let mut f = ProperFraction::constant(feedthrough);
        f.order = K.min(TRANSFER_CAPACITY);
        for (o, v) in f.den.iter_mut().zip(den) {
            *o = v;
        }
        for (o, v) in f.num.iter_mut().zip(num) {
            *o = v;
        }
        f.cancel_common_s();
        f
    }

    /// Cancels the power of s that divides both a(s) and D a(s) + c(s) exactly (a_n = c_n = 0):
    /// a pair whose gravity block has exact zeros (a joint that gravity does not load) keeps
    /// such a factor in the closed form, derived for a generic block.
    #[inline]
    pub fn cancel_common_s(&mut self) {
        while let Some(k) = self.order.checked_sub(1) {
            match (self.den.get(k), self.num.get(k)) {
                (Some(a), Some(c)) if *a == 0.0 && *c == 0.0 => self.order = k,
                _ => break,
            }
        }
    }

    /// a₁…aₙ.
    #[inline]
    pub fn den(&self) -> &[f64] {
        self.den.get(..self.order).unwrap_or(&self.den)
    }

    /// c₁…cₙ.
    #[inline]
    pub fn num(&self) -> &[f64] {
        self.num.get(..self.order).unwrap_or(&self.num)
    }
}

/// The entries D_ij(s) of a decoupler of a pair at one configuration, realization-ready.
/// For [`DecouplerStructure::Inverted`], `[0][1]` and `[1][0]` hold the loop's ratios
/// d₁₂ = G₁₂/G₁₁ and d₂₁ = G₂₁/G₂₂ and the diagonal holds 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecouplerCoefficients {
    /// Which decoupler.
    pub structure: DecouplerStructure,
    /// D_ij(s), `[i][j]`.
    pub entries: [[ProperFraction; 2]; 2],
}
