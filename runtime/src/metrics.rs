//! Interaction metrics (5.25)–(5.37): RGA, RGA-number, Gershgorin radii and ratios, and
//! step-response metrics.

use crate::lti::C64;
use nalgebra::DMatrix;

/// A singular transfer matrix, where the RGA is not defined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("G is singular: the RGA is not defined")]
pub struct SingularGain;

/// Λ(G) = G ∘ (G⁻¹)ᵀ (5.30).
pub fn rga(g: &DMatrix<C64>) -> Result<DMatrix<C64>, SingularGain> {
    let inv = g.clone().try_inverse().ok_or(SingularGain)?;
    Ok(g.component_mul(&inv.transpose()))
}

/// RGA-number ‖Λ − I‖_sum = Σ_ij |λ_ij − δ_ij| (Skogestad & Postlethwaite); for a 2×2 G it is
/// 4 |1 − λ₁₁|, twice the thesis's Σ_{j≠i} |λ_ij| (5.29).
pub fn rga_number(l: &DMatrix<C64>) -> f64 {
    let mut s = 0.0;
    for i in 0..l.nrows() {
        for j in 0..l.ncols() {
            let delta = if i == j { 1.0 } else { 0.0 };
            s += (l[(i, j)] - C64::new(delta, 0.0)).norm();
        }
    }
    s
}

/// Gershgorin radii R_i = Σ_{j≠i} |G_ij| and ratios ζ_i = R_i / |G_ii|.
pub fn gershgorin(g: &DMatrix<C64>) -> (Vec<f64>, Vec<f64>) {
    let n = g.nrows();
    let radii: Vec<f64> = (0..n)
        .map(|i| (0..n).filter(|&j| j != i).map(|j| g[(i, j)].norm()).sum())
        .collect();
    let ratios = radii.iter().enumerate().map(|(i, r)| r / g[(i, i)].norm()).collect();
    (radii, ratios)
}

/// The most points a frequency grid may have (checked before anything is allocated).
pub const MAX_GRID_POINTS: usize = 100_000;

/// `points` log-spaced frequencies from `min` to `max` (rad/s).
/// A frequency grid that cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("frequency grid needs finite 0 < min < max and 2 to {MAX_GRID_POINTS} points (got {min}, {max}, {points})")]
pub struct GridError {
    pub min: f64,
    pub max: f64,
    pub points: usize,
}

pub fn log_grid(min: f64, max: f64, points: usize) -> Result<Vec<f64>, GridError> {
    if !(min > 0.0 && max > min && max.is_finite() && (2..=MAX_GRID_POINTS).contains(&points)) {
        return Err(GridError { min, max, points });
    }
    Ok((0..points)
        .map(|k| min * (max / min).powf(k as f64 / (points - 1) as f64))
        .collect())
}

/// Step-response metrics of one channel against a constant reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetrics {
    pub rmse: f64,
    /// max |y| − |y_ref| (absolute, the thesis's; for a zero reference, the largest excursion).
    pub overshoot: f64,
    /// Last time outside the band; `None` when the response never leaves it, ∞ when it is
    /// still outside at the end of the record (it does not settle within the window).
    pub settling_time: Option<f64>,
    /// The stepinfo overshoot: 100 (peak − y_final) / |y_final − y₀| ≥ 0, peak taken in the
    /// direction of the step, y_final the last sample; `None` for a stationary axis (no step).
    pub overshoot_pct: Option<f64>,
    /// 10–90 % rise time of y₀ → y_final [s]; `None` without a step or when not reached.
    pub rise_time: Option<f64>,
    /// Time of the peak (in the step's direction) after the step [s]; `None` without a step.
    pub peak_time: Option<f64>,
    /// The window measured: from the step to the last sample [s].
    pub window: f64,
}

/// RMSE, absolute overshoot and settling time (band = `band` × |reference|, or `band`
/// absolute for a zero reference) of `y` sampled at `t` after a step at `t0`; and the
/// stepinfo figures (overshoot %, rise and peak time) when the reference is non-zero.
pub fn step_metrics(t: &[f64], y: &[f64], reference: f64, t0: f64, band: f64) -> StepMetrics {
    let pairs: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(ti, _)| **ti >= t0)
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = pairs.len().max(1) as f64;
    let rmse = (pairs.iter().map(|(_, v)| (v - reference).powi(2)).sum::<f64>() / n).sqrt();
    let peak = pairs.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max);
    let overshoot = peak - reference.abs();
    let width = if reference == 0.0 { band } else { band * reference.abs() };
    let outside = |v: f64| (v - reference).abs() > width;
    let settling_time = match pairs.last() {
        Some((_, v)) if outside(*v) => Some(f64::INFINITY),
        _ => pairs.iter().rev().find(|(_, v)| outside(*v)).map(|(ti, _)| ti - t0),
    };
    let (overshoot_pct, rise_time, peak_time) = match (pairs.first(), pairs.last()) {
        (Some(&(_, y0)), Some(&(_, y_final))) if reference != 0.0 && (y_final - y0).abs() > 0.0 => {
            // Everything in the step's direction: d (y − y₀) rises from 0 to |y_final − y₀|.
            let d = (y_final - y0).signum();
            let span = (y_final - y0).abs();
            let rel = |v: f64| d * (v - y0);
            let (tp, top) = pairs
                .iter()
                .map(|(ti, v)| (*ti, rel(*v)))
                .fold((t0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
            let first = |level: f64| pairs.iter().find(|(_, v)| rel(*v) >= level * span).map(|(ti, _)| *ti);
            let rise = match (first(0.1), first(0.9)) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            };
            (Some(100.0 * ((top - span) / span).max(0.0)), rise, Some(tp - t0))
        }
        _ => (None, None, None),
    };
    StepMetrics {
        rmse,
        overshoot,
        settling_time,
        overshoot_pct,
        rise_time,
        peak_time,
        window: pairs.last().map_or(0.0, |(ti, _)| ti - t0),
    }
}
