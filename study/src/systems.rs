//! The systems the decoupling study compares and the diagonal each one's decentralized
//! controller is tuned on (thesis section 5.4).

use crate::StudyError;
use flexjoint_runtime::decouple::{Decoupler, DesignError, Kind, Realization, Variant};
use flexjoint_runtime::lti::{C64, Output, Poly, Rational, Tf2};

/// One of the six closed-loop systems of tables 5.1–5.7.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum System {
    Original,
    Static,
    Svd,
    Ideal,
    Simplified,
    Inverted,
}

impl System {
    pub const ALL: [System; 6] = [
        System::Original,
        System::Static,
        System::Svd,
        System::Ideal,
        System::Simplified,
        System::Inverted,
    ];

    /// The name in `metrics.csv`: the decoupler's ([`Kind::name`]).
    pub fn name(self) -> &'static str {
        self.kind(1.0, 1.0).map_or("original", Kind::name)
    }

    /// The column title of the tables: the decoupler's ([`Kind::title`]).
    pub fn title(self) -> &'static str {
        self.kind(1.0, 1.0).map_or("Original", Kind::title)
    }

    /// The decoupler's kind (`None` for the original system). Static at ω₀ = `static_omega`,
    /// SVD at `svd_omega` (the seed: 1 and 10 rad/s).
    pub fn kind(self, static_omega: f64, svd_omega: f64) -> Option<Kind> {
        match self {
            System::Original => None,
            System::Static => Some(Kind::Static { omega0: static_omega }),
            System::Svd => Some(Kind::Svd { omega0: svd_omega }),
            System::Ideal => Some(Kind::Ideal),
            System::Simplified => Some(Kind::Simplified(Variant::V1)),
            System::Inverted => Some(Kind::Inverted),
        }
    }
}

/// A controller of the nonlinear experiment (tables 5.8–5.10, plus feedback linearization).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Scheme {
    /// The original system's decentralized PIDs.
    Decentralized,
    /// The simplified system's PIDs behind the simplified decoupler re-designed every cycle.
    LpvSimplified,
    /// The inverted system's PIDs behind the inverted decoupler re-designed every cycle.
    LpvInverted,
    /// The EJM feedback-linearization law with friction feedforward.
    FeedbackLinearization,
    /// The simplified decoupler designed at q₀ = 0 and never re-designed (what scheduling is
    /// compared with).
    FrozenSimplified,
    /// The inverted decoupler designed at q₀ = 0 and never re-designed.
    FrozenInverted,
    /// The decentralized PIDs plus the model's inverse-dynamics feedforward of the reference
    /// (docs/loop.md, "Feedforward"): the production baseline.
    DecentralizedFf,
    /// LPV simplified on top of the feedforward.
    LpvSimplifiedFf,
    /// LPV inverted on top of the feedforward.
    LpvInvertedFf,
}

impl Scheme {
    pub const ALL: [Scheme; 9] = [
        Scheme::Decentralized,
        Scheme::LpvSimplified,
        Scheme::LpvInverted,
        Scheme::FeedbackLinearization,
        Scheme::FrozenSimplified,
        Scheme::FrozenInverted,
        Scheme::DecentralizedFf,
        Scheme::LpvSimplifiedFf,
        Scheme::LpvInvertedFf,
    ];

    /// The controllers the two loops are compared on: the thesis's, and the decentralized
    /// and LPV ones on top of feedforward.
    pub const LOOP_COMPARISON: [Scheme; 7] = [
        Scheme::Decentralized,
        Scheme::LpvSimplified,
        Scheme::LpvInverted,
        Scheme::FeedbackLinearization,
        Scheme::DecentralizedFf,
        Scheme::LpvSimplifiedFf,
        Scheme::LpvInvertedFf,
    ];

    /// The thesis's controllers (tables 5.8–5.10) and feedback linearization.
    pub const THESIS: [Scheme; 4] = [
        Scheme::Decentralized,
        Scheme::LpvSimplified,
        Scheme::LpvInverted,
        Scheme::FeedbackLinearization,
    ];

    /// The name in `metrics.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Decentralized => "decentralized",
            Scheme::LpvSimplified => "lpv_simplified",
            Scheme::LpvInverted => "lpv_inverted",
            Scheme::FeedbackLinearization => "fl",
            Scheme::FrozenSimplified => "frozen_simplified",
            Scheme::FrozenInverted => "frozen_inverted",
            Scheme::DecentralizedFf => "decentralized_ff",
            Scheme::LpvSimplifiedFf => "lpv_simplified_ff",
            Scheme::LpvInvertedFf => "lpv_inverted_ff",
        }
    }

    /// The column title of the tables.
    pub fn title(self) -> &'static str {
        match self {
            Scheme::Decentralized => "Decentralized",
            Scheme::LpvSimplified => "LPV Simplified",
            Scheme::LpvInverted => "LPV Inverted",
            Scheme::FeedbackLinearization => "Feedback linearization",
            Scheme::FrozenSimplified => "Frozen Simplified",
            Scheme::FrozenInverted => "Frozen Inverted",
            Scheme::DecentralizedFf => "Decentralized + FF",
            Scheme::LpvSimplifiedFf => "LPV Simplified + FF",
            Scheme::LpvInvertedFf => "LPV Inverted + FF",
        }
    }

    /// The system whose tuned q loops a decoupled scheme runs and the LPV decoupler's kind;
    /// `None` for feedback linearization.
    pub fn decoupled(self) -> Option<(System, Option<Kind>)> {
        match self {
            Scheme::Decentralized => Some((System::Original, None)),
            Scheme::LpvSimplified => Some((System::Simplified, Some(Kind::Simplified(Variant::V1)))),
            Scheme::LpvInverted => Some((System::Inverted, Some(Kind::Inverted))),
            Scheme::FeedbackLinearization => None,
            Scheme::FrozenSimplified => Some((System::Simplified, None)),
            Scheme::FrozenInverted => Some((System::Inverted, None)),
            Scheme::DecentralizedFf => Scheme::Decentralized.decoupled(),
            Scheme::LpvSimplifiedFf => Scheme::LpvSimplified.decoupled(),
            Scheme::LpvInvertedFf => Scheme::LpvInverted.decoupled(),
        }
    }

    /// The scheme adds the model's feedforward of the reference.
    pub fn feedforward(self) -> bool {
        matches!(
            self,
            Scheme::DecentralizedFf | Scheme::LpvSimplifiedFf | Scheme::LpvInvertedFf
        )
    }
}

impl std::fmt::Display for Scheme {
    /// The name in `metrics.csv`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a row, trace or failed run of the study is about: a closed-loop system of the LTI
/// and LPV experiments, or a controller of the nonlinear experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Subject {
    System(System),
    Scheme(Scheme),
}

impl Subject {
    /// The name in `metrics.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Subject::System(s) => s.name(),
            Subject::Scheme(c) => c.name(),
        }
    }

    /// The column title of the tables.
    pub fn title(self) -> &'static str {
        match self {
            Subject::System(s) => s.title(),
            Subject::Scheme(c) => c.title(),
        }
    }

    /// The subject of a name in `metrics.csv`.
    pub fn from_name(name: &str) -> Option<Subject> {
        System::ALL
            .iter()
            .map(|s| Subject::System(*s))
            .chain(Scheme::ALL.iter().map(|c| Subject::Scheme(*c)))
            .find(|s| s.name() == name)
    }
}

impl From<System> for Subject {
    fn from(s: System) -> Self {
        Subject::System(s)
    }
}

impl From<Scheme> for Subject {
    fn from(c: Scheme) -> Self {
        Subject::Scheme(c)
    }
}

/// The plant's closed-form transfer matrices at a configuration (generated code).
#[derive(Clone, Copy)]
pub struct Transfers<'a> {
    source: &'a dyn TransferSource,
}

/// Where the study reads G(s, q): the closed forms of a 2-axis robot (compiled, run-time,
/// or a joint pair of a larger one).
pub trait TransferSource {
    /// G_q (motor torque τ_m → joint position q) or, with `theta`, G_θ (→ motor position θ).
    fn closed_form(&self, q: &[f64; 2], theta: bool) -> Option<Tf2>;
    /// The closed-form coefficients of a dynamic decoupler designed on G_q at q, where the
    /// robot has them.
    fn closed_form_decoupler(
        &self,
        q: &[f64; 2],
        structure: flexjoint_runtime::DecouplerStructure,
    ) -> Option<flexjoint_runtime::DecouplerCoefficients>;
}

impl<R: flexjoint_runtime::ElasticDynamics<2>> TransferSource for R {
    fn closed_form(&self, q: &[f64; 2], theta: bool) -> Option<Tf2> {
        self.transfer_pair(q, 0, 1, theta).map(|c| Tf2::from_coefficients(&c))
    }
    fn closed_form_decoupler(
        &self,
        q: &[f64; 2],
        structure: flexjoint_runtime::DecouplerStructure,
    ) -> Option<flexjoint_runtime::DecouplerCoefficients> {
        self.decoupler_pair(q, 0, 1, structure)
    }
}

impl<'a> Transfers<'a> {
    /// The closed forms of `robot`; an error when it has none for its pair.
    pub fn new(robot: &'a dyn TransferSource) -> Result<Self, StudyError> {
        for theta in [false, true] {
            if robot.closed_form(&[0.0; 2], theta).is_none() {
                return Err(StudyError::NoTransferMatrix);
            }
        }
        Ok(Transfers { source: robot })
    }

    /// G for `out` at `q` (velocity outputs: s·G). [`Transfers::new`] checked that the
    /// closed forms exist, so the NaN fallback (refused by every design step) never shows.
    pub fn of(&self, out: Output, q: &[f64; 2]) -> Tf2 {
        let theta = matches!(out, Output::Theta | Output::Thetad);
        let g = self.source.closed_form(q, theta).unwrap_or_else(|| Tf2 {
            den: Poly::new(&[f64::NAN]),
            num: [[Poly::new(&[f64::NAN]); 2]; 2],
        });
        if matches!(out, Output::Qd | Output::Thetad) {
            g.derivative()
        } else {
            g
        }
    }
}

impl Transfers<'_> {
    /// The LPV refresh of `kind` at q (5.38)–(5.40) into `real`: from the robot's closed-form
    /// decoupler coefficients where it has them, else [`Decoupler::formulas`] on G_q(q) — the
    /// same decoupler to round-off (`tests/tests/decouplers.rs`).
    pub fn refresh_lpv(&self, kind: Kind, q: &[f64; 2], real: &mut Realization) -> Result<(), DesignError> {
        match kind.structure().and_then(|s| self.source.closed_form_decoupler(q, s)) {
            Some(c) => real.refresh_closed_form(&c),
            None => {
                real.refresh(&Decoupler::formulas(kind, &self.of(Output::Q, q))?);
                Ok(())
            }
        }
    }
}

/// The system's decoupler designed on G.
pub fn decoupler(system: System, g: &Tf2, static_omega: f64, svd_omega: f64) -> Result<Decoupler, DesignError> {
    match system.kind(static_omega, svd_omega) {
        None => Ok(Decoupler::None),
        Some(kind) => Decoupler::design(kind, g),
    }
}

/// The diagonal entries of the system the controller sees (G D, or Uᵀ G V for SVD), as
/// rational functions: G_ii for the original, ideal and inverted systems; (G D)_ii for
/// static and SVD; det G / G_jj for simplified (4.41), with the common factor den cancelled.
pub fn diagonal(system: System, d: &Decoupler, g: &Tf2) -> [Rational; 2] {
    let n = &g.num;
    if matches!(system, System::Original | System::Ideal | System::Inverted) {
        return std::array::from_fn(|i| Rational::new(n[i][i], g.den));
    }
    match d {
        Decoupler::None | Decoupler::Inverted { .. } => std::array::from_fn(|i| Rational::new(n[i][i], g.den)),
        Decoupler::Constant(m) => {
            std::array::from_fn(|i| Rational::new(n[i][0].scale(m[0][i]).add(&n[i][1].scale(m[1][i])), g.den))
        }
        Decoupler::Svd { pre, post } => std::array::from_fn(|i| {
            // (Uᵀ G V)_ii = Σ_{k,l} post_ik G_kl pre_li.
            let mut acc = Poly::new(&[0.0]);
            for k in 0..2 {
                for l in 0..2 {
                    acc = acc.add(&n[k][l].scale(post[i][k] * pre[l][i]));
                }
            }
            Rational::new(acc, g.den)
        }),
        Decoupler::Dynamic(_) => {
            let det = n[0][0].mul(&n[1][1]).add(&n[0][1].mul(&n[1][0]).scale(-1.0));
            [cancel_den(&det, g, n[1][1]), cancel_den(&det, g, n[0][0])]
        }
    }
}

/// det N / (den · n_jj) with the common factor cancelled: det G = det N / den² has the poles
/// of den only once, so den₀ = den / sᵏ (its roots away from 0) divides det N, and
/// det N / (den · n_jj) = (det N / den₀) / (sᵏ n_jj). The division is checked by evaluation;
/// when it fails the uncancelled form is kept.
fn cancel_den(det: &Poly, g: &Tf2, njj: Poly) -> Rational {
    let full = Rational::new(*det, g.den.mul(&njj));
    let c = g.den.coeffs();
    let k = c.iter().rev().take_while(|v| **v == 0.0).count().min(c.len() - 1);
    let den0 = Poly::new(&c[..c.len() - k]);
    let (mut quot, _rem) = det.div_rem(&den0);
    let mut rest = njj;
    for _ in 0..k {
        rest = rest.times_s();
    }
    // The quotient's zeros at s = 0 that pair with den's: round-off of the division when
    // det K_g = 0 puts them within 1e-9 of the nearest other root (ur5's (2, 3) at q = 0: a
    // zero at 1e-16 rad/s against a pole at 0); they are exact zeros of the model.
    let nearest = den0.roots().iter().map(|r| r.norm()).fold(f64::INFINITY, f64::min);
    let mut v = quot.coeffs().to_vec();
    for z in 0..if nearest.is_finite() { k } else { 0 } {
        let n = v.len();
        let (Some(&c0), Some(&c1)) = (v.get(n.wrapping_sub(1 + z)), v.get(n.wrapping_sub(2 + z))) else {
            break;
        };
        if c0 != 0.0 && (c0 / c1).abs() > 1e-9 * nearest {
            break;
        }
        v[n - 1 - z] = 0.0;
    }
    quot = Poly::new(&v);
    let cancelled = Rational::new(quot, rest);
    let agrees = [0.3, 3.0, 30.0, 300.0].iter().all(|&w| {
        let s = C64::new(0.0, w);
        let (a, b) = (full.eval(s), cancelled.eval(s));
        (a - b).norm() <= 1e-7 * a.norm().max(1e-300)
    });
    if agrees { cancelled } else { full }
}
