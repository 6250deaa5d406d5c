//! Linear time-invariant systems: polynomials and rational functions in s, the closed-form
//! 2×2 transfer matrix, the linearized state space (docs/model.md §4) with its frequency
//! response, time-domain realization, exact discretization and stability margins.
//!
//! One implementation each: [`zoh`] is the one exact discretization, [`unwrap_degrees`] the
//! one phase unwrapping, [`Siso::advance`]'s Radau IIA step the one time step of a realization.

mod discretize;
mod frequency;
mod margins;
mod poly;
mod rational;
mod realization;
mod state_space;
mod tf2;

pub use discretize::zoh;
pub use frequency::{smith_div, unwrap_degrees};
pub use margins::{MIN_GAIN_MARGIN_DB, MIN_PHASE_MARGIN_DEG, Margins, margins, robust};
pub use poly::{POLY_CAP, Poly};
pub use rational::{Rational, feedback, fraction_rational, open_loop, times_s};
pub use realization::{Siso, proper_fraction};
pub use state_space::{Output, StateSpace};
pub use tf2::Tf2;

/// A complex number of f64.
pub type C64 = nalgebra::Complex<f64>;

/// Why a linear model or its response could not be formed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LtiError {
    #[error("M(q0) is not positive definite: no linearized model at this configuration")]
    MassMatrixNotPositiveDefinite,
    #[error("{matrix} is singular at ω = {omega} rad/s (a pole on the imaginary axis)")]
    Singular { matrix: &'static str, omega: f64 },
    #[error("the frequency response by impedance needs the physical constants the state space was built from")]
    NoPhysicalConstants,
    #[error("decoupling experiments need a 2-joint model, got {joints} joints")]
    NotAPair { joints: usize },
    #[error("the inverted decoupler's algebraic loop is ill-posed: 1 − d12(∞) d21(∞) = 0")]
    IllPosedInvertedLoop,
}
