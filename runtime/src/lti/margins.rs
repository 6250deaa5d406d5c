//! Gain and phase margins of a loop transfer.

use super::{C64, Rational};

/// Stability margins of a loop transfer L(s) under negative feedback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Smallest phase margin over the gain crossovers: the angle between L(jω_c) and −1 on the
    /// unit circle [deg], in [0, 180]; ∞ when |L| never crosses 1. (Closed-loop stability is
    /// decided from the poles, not from this.)
    pub phase_deg: f64,
    /// Smallest gain margin over the phase crossovers (∠L = −180° mod 360°), −20 log₁₀|L| [dB]; ∞ when there is none.
    pub gain_db: f64,
}

/// The margins of L on a log grid of 4000 points over 1e-3…1e6 rad/s (crossings interpolated
/// in log ω; the phase is unwrapped along the grid).
pub fn margins(l: &Rational) -> Margins {
    let n = 4000;
    let w: Vec<f64> = (0..n)
        .map(|k| 1e-3 * 10f64.powf(9.0 * k as f64 / (n - 1) as f64))
        .collect();
    let values: Vec<C64> = w.iter().map(|&wk| l.eval(C64::new(0.0, wk))).collect();
    let mag: Vec<f64> = values.iter().map(|v| 20.0 * v.norm().log10()).collect();
    let phase = super::unwrap_degrees(values.iter().map(|v| v.arg().to_degrees()));
    let mut out = Margins {
        phase_deg: f64::INFINITY,
        gain_db: f64::INFINITY,
    };
    for k in 0..n - 1 {
        let (m0, m1) = (mag[k], mag[k + 1]);
        if m0.is_finite() && m1.is_finite() && (m0 >= 0.0) != (m1 >= 0.0) {
            let f = m0 / (m0 - m1);
            let p = phase[k] + f * (phase[k + 1] - phase[k]);
            // Distance of ∠L from −180° (mod 360°).
            let wrapped = (p + 180.0).rem_euclid(360.0) - 180.0;
            out.phase_deg = out.phase_deg.min(180.0 - wrapped.abs());
        }
        let (c0, c1) = (
            ((phase[k] + 180.0) / 360.0).floor(),
            ((phase[k + 1] + 180.0) / 360.0).floor(),
        );
        if c0 != c1 && m0.is_finite() && m1.is_finite() {
            let target = 360.0 * c0.max(c1) - 180.0;
            let f = (target - phase[k]) / (phase[k + 1] - phase[k]);
            out.gain_db = out.gain_db.min(-(m0 + f * (m1 - m0)));
        }
    }
    out
}

/// The smallest margins a tuned design must keep: 45° of phase and 6 dB of gain.
pub const MIN_PHASE_MARGIN_DEG: f64 = 45.0;
pub const MIN_GAIN_MARGIN_DB: f64 = 6.0;

pub fn robust(m: &Margins) -> bool {
    m.phase_deg >= MIN_PHASE_MARGIN_DEG && m.gain_db >= MIN_GAIN_MARGIN_DB
}
