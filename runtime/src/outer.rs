//! Outer loops for the feedback-linearized chains of integrators q⁽ʳ⁾ = v.

/// Why poles cannot be placed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoleError {
    #[error("pole {pole} is not a finite negative number: the loop would not be stable")]
    Unstable { pole: f64 },
    #[error("the law's chain q⁽{needed}⁾ = v needs {needed} poles, got {got}")]
    Count { needed: usize, got: usize },
}

/// Gains α₀…α_{r−1} placing the poles of e⁽ʳ⁾ + α_{r−1} e⁽ʳ⁻¹⁾ + … + α₀ e = 0 at `poles`
/// (real, negative for stability): the coefficients of Π (s − pₖ).
pub fn chain_gains(poles: &[f64]) -> Result<Vec<f64>, PoleError> {
    if let Some(&pole) = poles.iter().find(|p| !(p.is_finite() && **p < 0.0)) {
        return Err(PoleError::Unstable { pole });
    }
    // Polynomial coefficients, lowest power first, monic.
    let mut c = vec![1.0];
    for p in poles {
        let mut next = vec![0.0; c.len() + 1];
        for (k, ck) in c.iter().enumerate() {
            next[k + 1] += ck;
            next[k] -= p * ck;
        }
        c = next;
    }
    c.pop();
    Ok(c)
}

/// v = y_d⁽ʳ⁾ + Σ_k α_k (y_d⁽ᵏ⁾ − y⁽ᵏ⁾), per joint; `y[k]` and `yd[k]` hold the k-th derivatives.
pub fn chain_control<const N: usize>(gains: &[f64], yd: &[[f64; N]; 5], y: &[[f64; N]; 4]) -> [f64; N] {
    let r = gains.len();
    std::array::from_fn(|i| {
        let mut v = yd[r][i];
        for (k, a) in gains.iter().enumerate() {
            v += a * (yd[k][i] - y[k][i]);
        }
        v
    })
}

#[cfg(test)]
mod tests {
    use super::chain_gains;

    #[test]
    fn gains_are_polynomial_coefficients() {
        // (s+1)(s+2)(s+3) = s³ + 6s² + 11s + 6
        assert_eq!(chain_gains(&[-1.0, -2.0, -3.0]).unwrap(), vec![6.0, 11.0, 6.0]);
        assert_eq!(
            chain_gains(&[-1.0, 0.5]).unwrap_err(),
            super::PoleError::Unstable { pole: 0.5 }
        );
    }
}
