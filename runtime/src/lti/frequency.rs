//! Frequency-response helpers: overflow-free complex division and phase unwrapping.

use super::C64;

/// Phases in degrees, unwrapped along their order (each within 180° of the one before).
pub fn unwrap_degrees(phases: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for mut p in phases {
        if let Some(prev) = out.last() {
            p += 360.0 * ((prev - p) / 360.0).round();
        }
        out.push(p);
    }
    out
}

/// a / b without intermediate over- or underflow (Smith, 1962).
pub fn smith_div(a: C64, b: C64) -> C64 {
    if b.re.abs() >= b.im.abs() {
        let r = b.im / b.re;
        let den = b.re + b.im * r;
        C64::new((a.re + a.im * r) / den, (a.im - a.re * r) / den)
    } else {
        let r = b.re / b.im;
        let den = b.re * r + b.im;
        C64::new((a.re * r + a.im) / den, (a.im * r - a.re) / den)
    }
}
