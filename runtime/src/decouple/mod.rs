//! The five linear decouplers of chapter 4 for a 2×2 G(s) = N(s)/den(s), corrected as in
//! docs/decouplers.md, as frequency-domain objects and as time-domain realizations.
//!
//! Dynamic decouplers are built from the numerators N only: common denominators of G_ij
//! and G_ii cancel (5.38)–(5.40).

use crate::lti::{C64, Poly, Rational, Siso, Tf2, proper_fraction};
use flexjoint_generated::{DecouplerCoefficients, DecouplerStructure, ProperFraction};
use nalgebra::{Matrix2, SVD};

pub mod axes;

/// The static decoupler's design frequency ω₀ [rad/s], the source's (docs/model.md §4).
pub const STATIC_OMEGA0: f64 = 1.0;
/// The SVD decoupler's design frequency ω₀ [rad/s], the source's (docs/model.md §4).
pub const SVD_OMEGA0: f64 = 10.0;

/// Which decoupler (thesis chapter 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// (4.10)/(4.15): D = G_r(jω₀)⁻¹ with the align algorithm's real approximation.
    Static { omega0: f64 },
    /// (4.25)–(4.31): G_r(jω₀) = U Σ Vᵀ, pre-compensator V, post-compensator Uᵀ.
    Svd { omega0: f64 },
    /// (4.36): D = G⁻¹ diag(G₁₁, G₂₂).
    Ideal,
    /// (4.41) (variant 1) and the three corrected variants with two unit entries.
    Simplified(Variant),
    /// (4.58)–(4.61): u₁ = c₁ − (G₁₂/G₁₁) u₂, u₂ = c₂ − (G₂₁/G₂₂) u₁.
    Inverted,
}

/// Simplified-decoupler variants (docs/decouplers.md): every one makes G D diagonal.
pub use flexjoint_generated::SimplifiedVariant as Variant;

impl Kind {
    /// Every decoupler of the library, at the source's design frequencies: the list the
    /// CLI offers (`--decoupler`), the study and the report iterate over.
    pub const ALL: [Kind; 8] = [
        Kind::Static { omega0: STATIC_OMEGA0 },
        Kind::Svd { omega0: SVD_OMEGA0 },
        Kind::Ideal,
        Kind::Simplified(Variant::V1),
        Kind::Simplified(Variant::V2),
        Kind::Simplified(Variant::V3),
        Kind::Simplified(Variant::V4),
        Kind::Inverted,
    ];

    /// The name on the command line and in `metrics.csv` (the dynamic decouplers': their
    /// structure's, as the generated functions carry it).
    pub fn name(self) -> &'static str {
        match (self, self.structure()) {
            (_, Some(s)) => s.name(),
            (Kind::Svd { .. }, None) => "svd",
            (_, None) => "static",
        }
    }

    /// The structure whose coefficients have closed forms in q (the dynamic decouplers);
    /// `None` for static and SVD, designed at jω₀.
    pub fn structure(self) -> Option<DecouplerStructure> {
        match self {
            Kind::Static { .. } | Kind::Svd { .. } => None,
            Kind::Ideal => Some(DecouplerStructure::Ideal),
            Kind::Simplified(v) => Some(DecouplerStructure::Simplified(v)),
            Kind::Inverted => Some(DecouplerStructure::Inverted),
        }
    }

    /// The title of tables and figures.
    pub fn title(self) -> &'static str {
        match self {
            Kind::Static { .. } => "Static",
            Kind::Svd { .. } => "SVD",
            Kind::Ideal => "Ideal",
            Kind::Simplified(Variant::V1) => "Simplified",
            Kind::Simplified(Variant::V2) => "Simplified (variant 2)",
            Kind::Simplified(Variant::V3) => "Simplified (variant 3)",
            Kind::Simplified(Variant::V4) => "Simplified (variant 4)",
            Kind::Inverted => "Inverted",
        }
    }

    /// What it is, with the thesis's equations (docs/decouplers.md).
    pub fn equation(self) -> &'static str {
        match self {
            Kind::Static { .. } => "(4.10)/(4.15): D = G_r(jω₀)⁻¹, the align algorithm's real approximation",
            Kind::Svd { .. } => "(4.25)–(4.31): G_r(jω₀) = U Σ Vᵀ, pre-compensator V, post-compensator Uᵀ",
            Kind::Ideal => "(4.36): D = G⁻¹ diag(G₁₁, G₂₂)",
            Kind::Simplified(Variant::V1) => "(4.41): [[1, −G₁₂/G₁₁], [−G₂₁/G₂₂, 1]]",
            Kind::Simplified(Variant::V2) => "[[−G₂₂/G₂₁, 1], [1, −G₁₁/G₁₂]]",
            Kind::Simplified(Variant::V3) => "[[−G₂₂/G₂₁, −G₁₂/G₁₁], [1, 1]]",
            Kind::Simplified(Variant::V4) => "[[1, 1], [−G₂₁/G₂₂, −G₁₁/G₁₂]]",
            Kind::Inverted => "(4.58)–(4.61): u₁ = c₁ − (G₁₂/G₁₁) u₂, u₂ = c₂ − (G₂₁/G₂₂) u₁",
        }
    }
}

/// `--decoupler NAME`: the names of [`Kind::ALL`], each with its equation as help.
#[cfg(feature = "clap")]
impl clap::ValueEnum for Kind {
    fn value_variants<'a>() -> &'a [Self] {
        &Kind::ALL
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()).help(self.equation()))
    }
}

/// Why a decoupler cannot be built at this configuration.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignError {
    /// G(jω₀) (or its real approximation) is singular.
    Singular { omega: f64 },
    /// An entry has more zeros than poles.
    Improper { entry: (usize, usize) },
    /// An entry has a pole in the right half plane: it would cancel a non-minimum-phase zero.
    UnstableCancellation { entry: (usize, usize), pole: C64 },
    /// The inverted structure's algebraic loop has no solution: 1 − d₁₂(∞) d₂₁(∞) ≈ 0.
    IllPosedLoop { value: f64 },
    /// A numerator is identically zero where it is divided by.
    ZeroEntry { entry: (usize, usize) },
    /// n axes: output `axis` is not reached by any torque (no relative degree).
    NoInverse { axis: usize },
    /// n axes: the decoupling matrix L = [c_i A^{r_i−1} B] is singular (no inverse system).
    SingularDecouplingMatrix,
    /// n axes: the realization's pole in the right half plane (an unstable cancellation).
    UnstableDecoupler { pole: C64 },
    /// n axes: dynamic decouplers are designed for position outputs (q, θ).
    PositionOutputOnly,
    /// This decoupler exists for a pair only.
    PairOnly { kind: Kind },
    /// The eigenvalue iteration on the decoupler's realization did not converge.
    PolesNotConverged,
    /// A closed-form coefficient is not finite at this configuration (the entry's
    /// denominator loses its leading term: a numerator of G divided by vanishes there).
    NonFinite { entry: (usize, usize) },
}

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignError::Singular { omega } => write!(f, "G(jω₀) is singular at ω₀ = {omega} rad/s"),
            DesignError::Improper { entry } => {
                write!(f, "entry D{}{} is improper (not realizable)", entry.0 + 1, entry.1 + 1)
            }
            DesignError::UnstableCancellation { entry, pole } => write!(
                f,
                "entry D{}{} has the unstable pole {:.4}{:+.4}j: it would cancel a right-half-plane zero of G",
                entry.0 + 1,
                entry.1 + 1,
                pole.re,
                pole.im
            ),
            DesignError::IllPosedLoop { value } => {
                write!(
                    f,
                    "the inverted decoupler's algebraic loop is ill-posed: 1 − d12(∞) d21(∞) = {value:e}"
                )
            }
            DesignError::NoInverse { axis } => write!(f, "no motor torque reaches output {}", axis + 1),
            DesignError::SingularDecouplingMatrix => {
                write!(
                    f,
                    "the decoupling matrix [c_i A^(r_i-1) B] is singular: G has no inverse system"
                )
            }
            DesignError::UnstableDecoupler { pole } => write!(
                f,
                "the decoupler has the unstable pole {:.4}{:+.4}j: it would cancel an unstable pole or a right-half-plane zero",
                pole.re, pole.im
            ),
            DesignError::PositionOutputOnly => write!(f, "n-axis dynamic decouplers are designed for q or θ"),
            DesignError::PolesNotConverged => write!(f, "the decoupler's poles could not be computed (no convergence)"),
            DesignError::PairOnly { kind } => write!(f, "the {} decoupler exists for a joint pair only", kind.name()),
            DesignError::NonFinite { entry } => write!(
                f,
                "entry D{}{} is not finite at this configuration (the numerator of G it divides by loses its leading term)",
                entry.0 + 1,
                entry.1 + 1
            ),
            DesignError::ZeroEntry { entry } => write!(
                f,
                "G{}{} is identically zero and is divided by",
                entry.0 + 1,
                entry.1 + 1
            ),
        }
    }
}

impl std::error::Error for DesignError {}

/// A designed decoupler.
// Inline, not boxed: an LPV refresh redesigns it every control cycle and must not allocate.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decoupler {
    /// No decoupling (D = I).
    None,
    /// Static: a real matrix.
    Constant([[f64; 2]; 2]),
    /// SVD: the system seen by the controller is post · G · pre; references map through post.
    Svd { pre: [[f64; 2]; 2], post: [[f64; 2]; 2] },
    /// Ideal or simplified: D(s) entries.
    Dynamic([[ProperFraction; 2]; 2]),
    /// Inverted: the two ratios in the feedback structure, d₁₂ = G₁₂/G₁₁ and d₂₁ = G₂₁/G₂₂.
    Inverted { d12: ProperFraction, d21: ProperFraction },
}

fn cmat(g: [[C64; 2]; 2]) -> nalgebra::Matrix2<C64> {
    nalgebra::Matrix2::new(g[0][0], g[0][1], g[1][0], g[1][1])
}

/// The align algorithm (4.25)–(4.31): a real matrix close to G₀ in phase-aligned sense.
pub fn align(g0: [[C64; 2]; 2]) -> Result<Matrix2<f64>, DesignError> {
    let g = cmat(g0);
    let gh = g.adjoint();
    let x = (gh * g)
        .map(|c| c.re)
        .try_inverse()
        .ok_or(DesignError::Singular { omega: f64::NAN })?;
    let xc = x.map(|v| C64::new(v, 0.0));
    let gxg = g * xc * g.transpose();
    let lam = nalgebra::Matrix2::from_diagonal(&nalgebra::Vector2::new(
        C64::from_polar(1.0, 0.5 * gxg[(0, 0)].arg()),
        C64::from_polar(1.0, 0.5 * gxg[(1, 1)].arg()),
    ));
    let k = x * (gh * lam).map(|c| c.re);
    k.try_inverse().ok_or(DesignError::Singular { omega: f64::NAN })
}

fn to_arr(m: &Matrix2<f64>) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

fn ratio(num: Poly, den: Poly, denom_entry: (usize, usize)) -> Result<Rational, DesignError> {
    if den.is_zero() {
        return Err(DesignError::ZeroEntry { entry: denom_entry });
    }
    Ok(Rational::new(num, den))
}

/// The realization-ready form of a designed entry; an improper one is refused.
fn fraction(r: Result<Rational, DesignError>, entry: (usize, usize)) -> Result<ProperFraction, DesignError> {
    let r = r?;
    proper_fraction(r.num.coeffs(), r.den.coeffs()).ok_or(DesignError::Improper { entry })
}

/// 1 − d₁₂(∞) d₂₁(∞) away from 0: the inverted structure's algebraic loop has a solution.
fn well_posed_loop(d12: &ProperFraction, d21: &ProperFraction) -> Result<(), DesignError> {
    let value = 1.0 - d12.feedthrough * d21.feedthrough;
    if value.abs() < 1e-9 {
        return Err(DesignError::IllPosedLoop { value });
    }
    Ok(())
}

/// What [`Decoupler::formulas`] would refuse of a closed form: non-finite coefficients (an
/// entry whose divisor loses its leading term) and an ill-posed loop.
fn check_closed_form(c: &DecouplerCoefficients) -> Result<(), DesignError> {
    for (i, row) in c.entries.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            // A sum is non-finite when any term is (NaN and ±∞ propagate).
            let sum = e.den().iter().chain(e.num()).fold(e.feedthrough, |acc, v| acc + v);
            if !sum.is_finite() {
                return Err(DesignError::NonFinite { entry: (i, j) });
            }
        }
    }
    if c.structure == DecouplerStructure::Inverted {
        well_posed_loop(&c.entries[0][1], &c.entries[1][0])?;
    }
    Ok(())
}

fn check(f: &ProperFraction, entry: (usize, usize)) -> Result<(), DesignError> {
    if let Some(p) = crate::lti::fraction_rational(f).unstable_poles().first() {
        return Err(DesignError::UnstableCancellation { entry, pole: *p });
    }
    Ok(())
}

impl Decoupler {
    /// Designs a decoupler for G(s) (for example G_q at q₀, or refreshed along q: LPV),
    /// checking that it is realizable: proper, no unstable cancellation, a well-posed loop.
    pub fn design(kind: Kind, g: &Tf2) -> Result<Self, DesignError> {
        let d = Self::formulas(kind, g)?;
        match &d {
            Decoupler::Dynamic(e) => {
                for (i, row) in e.iter().enumerate() {
                    for (j, r) in row.iter().enumerate() {
                        check(r, (i, j))?;
                    }
                }
            }
            Decoupler::Inverted { d12, d21 } => {
                check(d12, (0, 1))?;
                check(d21, (1, 0))?;
            }
            _ => {}
        }
        Ok(d)
    }

    /// The LPV refresh (5.38)–(5.40): the formulas of [`Decoupler::design`] at a new G(s, q),
    /// without the pole checks (they find roots and allocate; run them over a configuration
    /// grid at design time). Zero and improper entries and an ill-posed loop are still refused.
    pub fn formulas(kind: Kind, g: &Tf2) -> Result<Self, DesignError> {
        let n = &g.num;
        let one = ProperFraction::constant(1.0);
        let neg = |p: &Poly| p.scale(-1.0);
        match kind {
            Kind::Static { omega0 } => {
                let gr = align(g.eval(C64::new(0.0, omega0))).map_err(|_| DesignError::Singular { omega: omega0 })?;
                let d = gr.try_inverse().ok_or(DesignError::Singular { omega: omega0 })?;
                if d.iter().any(|v| !v.is_finite()) || gr.determinant().abs() < 1e-300 {
                    return Err(DesignError::Singular { omega: omega0 });
                }
                Ok(Decoupler::Constant(to_arr(&d)))
            }
            Kind::Svd { omega0 } => {
                let gr = align(g.eval(C64::new(0.0, omega0))).map_err(|_| DesignError::Singular { omega: omega0 })?;
                let svd = SVD::new(gr, true, true);
                let (u, vt) = (
                    svd.u.ok_or(DesignError::Singular { omega: omega0 })?,
                    svd.v_t.ok_or(DesignError::Singular { omega: omega0 })?,
                );
                if svd.singular_values.min() <= 1e-12 * svd.singular_values.max() {
                    return Err(DesignError::Singular { omega: omega0 });
                }
                Ok(Decoupler::Svd {
                    pre: to_arr(&vt.transpose()),
                    post: to_arr(&u.transpose()),
                })
            }
            Kind::Ideal => {
                let delta = n[0][0].mul(&n[1][1]).add(&neg(&n[0][1].mul(&n[1][0])));
                if delta.is_zero() {
                    return Err(DesignError::Singular { omega: 0.0 });
                }
                let diag = fraction(Ok(Rational::new(n[0][0].mul(&n[1][1]), delta)), (0, 0))?;
                let d = [
                    [
                        diag,
                        fraction(Ok(Rational::new(neg(&n[0][1].mul(&n[1][1])), delta)), (0, 1))?,
                    ],
                    [
                        fraction(Ok(Rational::new(neg(&n[1][0].mul(&n[0][0])), delta)), (1, 0))?,
                        diag,
                    ],
                ];
                Ok(Decoupler::Dynamic(d))
            }
            Kind::Simplified(v) => {
                let r12_11 = |e| fraction(ratio(neg(&n[0][1]), n[0][0], (0, 0)), e);
                let r21_22 = |e| fraction(ratio(neg(&n[1][0]), n[1][1], (1, 1)), e);
                let r22_21 = |e| fraction(ratio(neg(&n[1][1]), n[1][0], (1, 0)), e);
                let r11_12 = |e| fraction(ratio(neg(&n[0][0]), n[0][1], (0, 1)), e);
                let d = match v {
                    Variant::V1 => [[one, r12_11((0, 1))?], [r21_22((1, 0))?, one]],
                    Variant::V2 => [[r22_21((0, 0))?, one], [one, r11_12((1, 1))?]],
                    Variant::V3 => [[r22_21((0, 0))?, r12_11((0, 1))?], [one, one]],
                    Variant::V4 => [[one, one], [r21_22((1, 0))?, r11_12((1, 1))?]],
                };
                Ok(Decoupler::Dynamic(d))
            }
            Kind::Inverted => {
                let d12 = fraction(ratio(n[0][1], n[0][0], (0, 0)), (0, 1))?;
                let d21 = fraction(ratio(n[1][0], n[1][1], (1, 1)), (1, 0))?;
                Self::inverted(d12, d21)
            }
        }
    }

    /// The inverted structure, refused where its algebraic loop is ill-posed.
    fn inverted(d12: ProperFraction, d21: ProperFraction) -> Result<Self, DesignError> {
        well_posed_loop(&d12, &d21)?;
        Ok(Decoupler::Inverted { d12, d21 })
    }

    /// The LPV refresh from the generated closed form
    /// ([`flexjoint_generated::ElasticDynamics::decoupler_pair`]): the same decoupler as
    /// [`Decoupler::formulas`] on the transfer matrix at that q, to round-off, without
    /// forming it. Non-finite coefficients and an ill-posed loop are refused.
    pub fn from_closed_form(c: &DecouplerCoefficients) -> Result<Self, DesignError> {
        check_closed_form(c)?;
        match c.structure {
            DecouplerStructure::Inverted => Ok(Decoupler::Inverted {
                d12: c.entries[0][1],
                d21: c.entries[1][0],
            }),
            DecouplerStructure::Ideal | DecouplerStructure::Simplified(_) => Ok(Decoupler::Dynamic(c.entries)),
        }
    }

    /// D(s) (for SVD: the pre-compensator V).
    pub fn eval(&self, s: C64) -> [[C64; 2]; 2] {
        let c = |m: &[[f64; 2]; 2]| m.map(|r| r.map(|v| C64::new(v, 0.0)));
        match self {
            Decoupler::None => c(&[[1.0, 0.0], [0.0, 1.0]]),
            Decoupler::Constant(d) => c(d),
            Decoupler::Svd { pre, .. } => c(pre),
            Decoupler::Dynamic(d) => d.map(|r| r.map(|e| crate::lti::fraction_rational(&e).eval(s))),
            Decoupler::Inverted { d12, d21 } => {
                let (a, b) = (
                    crate::lti::fraction_rational(d12).eval(s),
                    crate::lti::fraction_rational(d21).eval(s),
                );
                let k = C64::new(1.0, 0.0) / (C64::new(1.0, 0.0) - a * b);
                [[k, -a * k], [-b * k, k]]
            }
        }
    }

    /// The system the decentralized controller sees: G D (Uᵀ G V for SVD).
    pub fn decoupled(&self, g: &Tf2, s: C64) -> [[C64; 2]; 2] {
        let gd = mul(g.eval(s), self.eval(s));
        match self {
            Decoupler::Svd { post, .. } => mul(post.map(|r| r.map(|v| C64::new(v, 0.0))), gd),
            _ => gd,
        }
    }
}

pub fn mul(a: [[C64; 2]; 2], b: [[C64; 2]; 2]) -> [[C64; 2]; 2] {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j]))
}
/// The largest α ∈ [0, 1] with |e_i + α f_i| ≤ limit_i for every i; `None` when no α in
/// [0, 1] fits.
pub fn direction_scale<const N: usize>(e: [f64; N], f: [f64; N], limit: [f64; N]) -> Option<f64> {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for i in 0..N {
        if f[i] == 0.0 {
            if e[i].abs() > limit[i] {
                return None;
            }
            continue;
        }
        let (a, b) = ((-limit[i] - e[i]) / f[i], (limit[i] - e[i]) / f[i]);
        lo = lo.max(a.min(b));
        hi = hi.min(a.max(b));
    }
    (lo <= hi && hi.is_finite()).then_some(hi)
}

/// Torques within their limits and the controller outputs that realize them (`None`: no
/// output realizes them; the loops hold).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturated {
    pub applied: [f64; 2],
    pub realized: Option<[f64; 2]>,
}

/// A decoupler running in time: u = D c, with states that carry over when the design is
/// refreshed at a new configuration (LPV).
#[derive(Debug, Clone)]
pub struct Realization {
    structure: Structure,
    entries: Option<[[Siso; 2]; 2]>,
    loops: Option<(Siso, Siso)>,
}

/// What a realization runs: the static matrices themselves, or which SISO blocks (their
/// coefficients live in the blocks only).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Structure {
    None,
    Constant([[f64; 2]; 2]),
    Svd { pre: [[f64; 2]; 2], post: [[f64; 2]; 2] },
    Dynamic,
    Inverted,
}

impl Realization {
    pub fn new(design: Decoupler) -> Self {
        let mut r = Realization {
            structure: Structure::None,
            entries: None,
            loops: None,
        };
        r.install(&design);
        r
    }

    fn install(&mut self, d: &Decoupler) {
        self.structure = match d {
            Decoupler::None => Structure::None,
            Decoupler::Constant(m) => Structure::Constant(*m),
            Decoupler::Svd { pre, post } => Structure::Svd { pre: *pre, post: *post },
            Decoupler::Dynamic(e) => {
                match &mut self.entries {
                    Some(s) => {
                        for (i, row) in e.iter().enumerate() {
                            for (j, r) in row.iter().enumerate() {
                                s[i][j].set_fraction(r);
                            }
                        }
                    }
                    None => self.entries = Some(e.map(|r| r.map(|x| Siso::from_fraction(&x)))),
                }
                Structure::Dynamic
            }
            Decoupler::Inverted { d12, d21 } => {
                match &mut self.loops {
                    Some((a, b)) => {
                        a.set_fraction(d12);
                        b.set_fraction(d21);
                    }
                    None => self.loops = Some((Siso::from_fraction(d12), Siso::from_fraction(d21))),
                }
                Structure::Inverted
            }
        };
    }

    /// Replaces the coefficients (LPV refresh), keeping the states.
    pub fn refresh(&mut self, d: &Decoupler) {
        self.install(d);
    }

    /// The LPV refresh from the generated closed form: what
    /// `refresh(&Decoupler::from_closed_form(c)?)` does, without building the design.
    pub fn refresh_closed_form(&mut self, c: &DecouplerCoefficients) -> Result<(), DesignError> {
        check_closed_form(c)?;
        match (c.structure, self.structure, &mut self.entries, &mut self.loops) {
            (DecouplerStructure::Inverted, Structure::Inverted, _, Some((a, b))) => {
                a.set_fraction(&c.entries[0][1]);
                b.set_fraction(&c.entries[1][0]);
            }
            (DecouplerStructure::Ideal | DecouplerStructure::Simplified(_), Structure::Dynamic, Some(e), _) => {
                for (row, new) in e.iter_mut().zip(&c.entries) {
                    for (s, f) in row.iter_mut().zip(new) {
                        s.set_fraction(f);
                    }
                }
            }
            _ => self.install(&Decoupler::from_closed_form(c)?),
        }
        Ok(())
    }

    /// The design it runs now (after LPV refreshes: the last one).
    pub fn design(&self) -> Decoupler {
        match (self.structure, &self.entries, &self.loops) {
            (Structure::Constant(m), _, _) => Decoupler::Constant(m),
            (Structure::Svd { pre, post }, _, _) => Decoupler::Svd { pre, post },
            (Structure::Dynamic, Some(e), _) => Decoupler::Dynamic(e.map(|r| r.map(|s| *s.fraction()))),
            (Structure::Inverted, _, Some((a, b))) => Decoupler::Inverted {
                d12: *a.fraction(),
                d21: *b.fraction(),
            },
            _ => Decoupler::None,
        }
    }

    /// Whether it decouples at all (not [`Decoupler::None`]).
    pub fn decouples(&self) -> bool {
        self.structure != Structure::None
    }

    /// u = D c at the current state (the inverted structure's algebraic loop solved).
    pub fn output(&self, c: [f64; 2]) -> [f64; 2] {
        match (&self.structure, &self.entries, &self.loops) {
            (Structure::None, _, _) => c,
            (Structure::Constant(d), _, _) | (Structure::Svd { pre: d, .. }, _, _) => {
                [d[0][0] * c[0] + d[0][1] * c[1], d[1][0] * c[0] + d[1][1] * c[1]]
            }
            (Structure::Dynamic, Some(e), _) => [
                e[0][0].output(c[0]) + e[0][1].output(c[1]),
                e[1][0].output(c[0]) + e[1][1].output(c[1]),
            ],
            (Structure::Inverted, _, Some((a, b))) => {
                // u1 = c1 − (y12 + d12 u2), u2 = c2 − (y21 + d21 u1).
                let (d12, d21) = (a.feedthrough(), b.feedthrough());
                let r1 = c[0] - a.state_output();
                let r2 = c[1] - b.state_output();
                let det = 1.0 - d12 * d21;
                [(r1 - d12 * r2) / det, (r2 - d21 * r1) / det]
            }
            _ => c,
        }
    }

    /// Advances the states by h with c held (the entries' own inputs held too).
    pub fn advance(&mut self, c: [f64; 2], h: f64) {
        // Only the inverted structure's loop filters read u.
        let u = if self.loops.is_some() { self.output(c) } else { c };
        self.advance_applied(c, u, h);
    }

    /// [`Realization::advance`] when the torques applied are `u` (saturated): the inverted
    /// structure's loop filters see what the actuators deliver.
    pub fn advance_applied(&mut self, c: [f64; 2], u: [f64; 2], h: f64) {
        if let Some(e) = &mut self.entries {
            // The two entries of a column take the same input: where they also have the same
            // chain and state (the ideal decoupler: one denominator), one step serves both.
            let [top, bottom] = e;
            for j in 0..2 {
                let shared = bottom[j].same_chain(&top[j]);
                top[j].advance(c[j], h);
                if shared {
                    bottom[j].x = top[j].x;
                } else {
                    bottom[j].advance(c[j], h);
                }
            }
        }
        if let Some((a, b)) = &mut self.loops {
            a.advance(u[1], h);
            b.advance(u[0], h);
        }
    }

    /// u = e + F c at the current state: the state part e and the feedthrough F of every
    /// structure (none: 0 and I; static and SVD: 0 and D; ideal and simplified: the entries'
    /// state outputs and D(∞); inverted: −L C x and L, L = [1 d12(∞); d21(∞) 1]⁻¹).
    pub fn affine(&self) -> ([f64; 2], [[f64; 2]; 2]) {
        let u0 = self.output([0.0, 0.0]);
        let (u1, u2) = (self.output([1.0, 0.0]), self.output([0.0, 1.0]));
        (u0, [[u1[0] - u0[0], u2[0] - u0[0]], [u1[1] - u0[1], u2[1] - u0[1]]])
    }

    /// What the actuators apply for the controller outputs `c` within ±`limit`, and the
    /// outputs that realize it. Without a decoupler each axis clamps alone. With one, the
    /// command vector keeps its direction (Walgama and Sternby, IEE Proc. D 140(4), 1993):
    /// the largest α ≤ 1 with every |e + α F c| within its limit scales c, so that G D α c
    /// stays diagonal and no loop receives the other's saturation; when even α = 0 does not
    /// fit (the state part alone exceeds a limit) the torques clamp and the outputs that
    /// realize them are [`Realization::realizable`]'s. While no limit acts: `c` and D c.
    pub fn saturate(&self, c: [f64; 2], limit: [f64; 2]) -> Saturated {
        let u = self.output(c);
        if (0..2).all(|i| u[i].abs() <= limit[i]) {
            return Saturated {
                applied: u,
                realized: Some(c),
            };
        }
        let clamp = |u: [f64; 2]| std::array::from_fn(|i| u[i].clamp(-limit[i], limit[i]));
        if !self.decouples() {
            let applied = clamp(u);
            return Saturated {
                applied,
                realized: Some(applied),
            };
        }
        let (e, f) = self.affine();
        let fc = [f[0][0] * c[0] + f[0][1] * c[1], f[1][0] * c[0] + f[1][1] * c[1]];
        if let Some(alpha) = direction_scale(e, fc, limit) {
            let realized = [alpha * c[0], alpha * c[1]];
            return Saturated {
                applied: clamp(self.output(realized)),
                realized: Some(realized),
            };
        }
        let applied = clamp(u);
        Saturated {
            applied,
            realized: self.realizable(applied),
        }
    }

    /// The controller outputs c_r that give the torques `applied` at the current state,
    /// `output(c_r) = applied`: what the controller realized when the actuators saturate
    /// (the conditioning technique, Hanus et al. 1987, applied to each structure). u = E x + F c
    /// for every structure (F = I, D, V, D(∞)), so c_r = F⁻¹(applied − E x); the inverted
    /// structure's loop gives c_r directly, c = u + [d12 ∗ u₂, d21 ∗ u₁] on the applied u.
    /// `None` when F is singular (a decoupler strictly proper on its diagonal).
    pub fn realizable(&self, applied: [f64; 2]) -> Option<[f64; 2]> {
        let solve = |f: [[f64; 2]; 2], b: [f64; 2]| {
            let det = f[0][0] * f[1][1] - f[0][1] * f[1][0];
            let scale = f.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            (det.abs() > 1e-12 * scale * scale && det.is_finite()).then(|| {
                [
                    (f[1][1] * b[0] - f[0][1] * b[1]) / det,
                    (f[0][0] * b[1] - f[1][0] * b[0]) / det,
                ]
            })
        };
        match (&self.structure, &self.entries, &self.loops) {
            (Structure::None, _, _) => Some(applied),
            (Structure::Constant(d), _, _) | (Structure::Svd { pre: d, .. }, _, _) => solve(*d, applied),
            (Structure::Dynamic, Some(e), _) => {
                let f = [
                    [e[0][0].feedthrough(), e[0][1].feedthrough()],
                    [e[1][0].feedthrough(), e[1][1].feedthrough()],
                ];
                let s = [
                    e[0][0].state_output() + e[0][1].state_output(),
                    e[1][0].state_output() + e[1][1].state_output(),
                ];
                solve(f, [applied[0] - s[0], applied[1] - s[1]])
            }
            (Structure::Inverted, _, Some((a, b))) => Some([
                applied[0] + a.state_output() + a.feedthrough() * applied[1],
                applied[1] + b.state_output() + b.feedthrough() * applied[0],
            ]),
            _ => None,
        }
    }

    /// Maps a reference into the coordinates the controller works in (Uᵀ r for SVD).
    pub fn map_reference(&self, r: [f64; 2]) -> [f64; 2] {
        match &self.structure {
            Structure::Svd { post, .. } => [
                post[0][0] * r[0] + post[0][1] * r[1],
                post[1][0] * r[0] + post[1][1] * r[1],
            ],
            _ => r,
        }
    }

    /// Maps measured outputs likewise (Uᵀ y for SVD).
    pub fn map_output(&self, y: [f64; 2]) -> [f64; 2] {
        self.map_reference(y)
    }

    /// The SISO blocks (for analysis): entries of a dynamic decoupler, or the two loop ratios.
    pub fn blocks(&self) -> Vec<Siso> {
        let mut v = Vec::new();
        if let Some(e) = &self.entries {
            v.extend(e.iter().flatten().copied());
        }
        if let Some((a, b)) = &self.loops {
            v.push(*a);
            v.push(*b);
        }
        v
    }
}
