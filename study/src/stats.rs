//! Statistics of the robustness study: quantiles and percentile-bootstrap confidence
//! intervals (Efron and Tibshirani, "An Introduction to the Bootstrap", 1993, ch. 13), with
//! a fixed seed so that a study's intervals are reproducible.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// The q-th quantile (0…1) of the finite values, by linear interpolation; NaN for none.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    sorted_quantile(&s, q)
}

fn sorted_quantile(s: &[f64], q: f64) -> f64 {
    let pos = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    s[lo] + (s[hi] - s[lo]) * (pos - lo as f64)
}

/// A statistic with its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub estimate: f64,
    pub low: f64,
    pub high: f64,
    /// The number of values it is computed from.
    pub n: usize,
}

impl Interval {
    /// Whether the interval lies wholly below `x` (or wholly above: `above`).
    pub fn below(&self, x: f64) -> bool {
        self.high < x
    }
    pub fn above(&self, x: f64) -> bool {
        self.low > x
    }
}

/// Bootstrap resamples of every interval.
pub const RESAMPLES: usize = 2000;
/// The fewest values an interval is computed from: below 10 the percentile bootstrap is
/// unreliable (and without assumptions a 95 % interval of a median does not even exist below
/// 6 values: [min, max] of 5 covers it with probability 94 %), so a verdict is inconclusive.
pub const MIN_VALUES: usize = 10;

/// The `q`-quantile of the finite values with its 95 % percentile-bootstrap interval
/// ([`RESAMPLES`] resamples with replacement, seeded by `seed`); `None` below [`MIN_VALUES`].
pub fn quantile_interval(v: &[f64], q: f64, seed: u64) -> Option<Interval> {
    let values: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = values.len();
    if n < MIN_VALUES {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = Vec::with_capacity(RESAMPLES);
    let mut draw = vec![0.0; n];
    for _ in 0..RESAMPLES {
        for d in draw.iter_mut() {
            *d = values[(rng.next_u64() % n as u64) as usize];
        }
        draw.sort_by(f64::total_cmp);
        stats.push(sorted_quantile(&draw, q));
    }
    stats.sort_by(f64::total_cmp);
    Some(Interval {
        estimate: quantile(&values, q),
        low: sorted_quantile(&stats, 0.025),
        high: sorted_quantile(&stats, 0.975),
        n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_covers_a_known_median_and_narrows_with_n() {
        // Values 1…n: the median is (n+1)/2; the interval covers it and shrinks like 1/√n.
        let wide = quantile_interval(&(1..=20).map(f64::from).collect::<Vec<_>>(), 0.5, 7).unwrap();
        let narrow = quantile_interval(&(1..=2000).map(|k| f64::from(k) / 100.0).collect::<Vec<_>>(), 0.5, 7).unwrap();
        assert_eq!(wide.estimate, 10.5);
        assert!(wide.low < 10.5 && wide.high > 10.5, "{wide:?}");
        assert!((narrow.high - narrow.low) / 20.0 < (wide.high - wide.low) / 20.0);
        assert!(quantile_interval(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0], 0.5, 1).is_none());
        // Deterministic for a seed.
        let v: Vec<f64> = (0..12).map(|k| f64::from(k * 7 % 12)).collect();
        assert_eq!(quantile_interval(&v, 0.9, 3), quantile_interval(&v, 0.9, 3));
    }
}

/// The five quantiles a box plot draws: whiskers at 5 % and 95 %, the box at the quartiles,
/// the median (NaN without finite values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxPlot {
    pub p05: f64,
    pub p25: f64,
    pub p50: f64,
    pub p75: f64,
    pub p95: f64,
}

impl BoxPlot {
    pub fn of(values: &[f64]) -> BoxPlot {
        let q = |p| quantile(values, p);
        BoxPlot {
            p05: q(0.05),
            p25: q(0.25),
            p50: q(0.5),
            p75: q(0.75),
            p95: q(0.95),
        }
    }
}
