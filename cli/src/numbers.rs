//! Strict parsing of numeric command-line values.

/// A numeric flag value that cannot be used, naming the flag and the text given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FlagError {
    #[error("{flag}: `{word}` is not a number")]
    NotANumber { flag: String, word: String },
    #[error("{flag}: `{word}` is not finite")]
    NotFinite { flag: String, word: String },
    #[error("{flag} has {got} value(s); the robot has {joints} joint(s)")]
    Count { flag: String, got: usize, joints: usize },
    #[error("--pair {text}: two different joint numbers from 1 to {joints}")]
    Pair { text: String, joints: usize },
    #[error("--range {text}: {reason}")]
    Range { text: String, reason: String },
}

/// A comma-separated list of exactly `n` finite numbers.
pub fn list(flag: &str, text: &str, n: usize) -> Result<Vec<f64>, FlagError> {
    let mut out = Vec::with_capacity(n);
    for word in text.split(',') {
        let w = word.trim();
        let v: f64 = w.parse().map_err(|_| FlagError::NotANumber {
            flag: flag.into(),
            word: w.into(),
        })?;
        if !v.is_finite() {
            return Err(FlagError::NotFinite {
                flag: flag.into(),
                word: w.into(),
            });
        }
        out.push(v);
    }
    if out.len() != n {
        return Err(FlagError::Count {
            flag: flag.into(),
            got: out.len(),
            joints: n,
        });
    }
    Ok(out)
}

/// `--pair I,J`: two different 1-based joint numbers of an `n`-joint robot, as 0-based
/// `(i, j)` with i < j.
pub fn pair(text: &str, n: usize) -> Result<(usize, usize), FlagError> {
    let v = list("--pair", text, 2)?;
    let ok = |x: f64| x.fract() == 0.0 && x >= 1.0 && x <= n as f64;
    if !(ok(v[0]) && ok(v[1]) && v[0] != v[1]) {
        return Err(FlagError::Pair {
            text: text.into(),
            joints: n,
        });
    }
    let (a, b) = (v[0] as usize - 1, v[1] as usize - 1);
    Ok((a.min(b), a.max(b)))
}

#[cfg(test)]
mod tests {
    use super::{list, pair};

    #[test]
    fn parses_and_rejects() {
        assert_eq!(list("--q", "0.5, -1,2e-3", 3), Ok(vec![0.5, -1.0, 0.002]));
        let text = |r: Result<Vec<f64>, super::FlagError>| r.unwrap_err().to_string();
        assert_eq!(text(list("--q", "1,x", 2)), "--q: `x` is not a number");
        assert_eq!(text(list("--q", "1,inf", 2)), "--q: `inf` is not finite");
        assert_eq!(
            text(list("--qd", "1,2,3", 2)),
            "--qd has 3 value(s); the robot has 2 joint(s)"
        );
        assert_eq!(text(list("--q", "", 1)), "--q: `` is not a number");
        assert_eq!(pair("3,2", 6), Ok((1, 2)));
        for bad in ["1,1", "0,2", "2,7", "1.5,2"] {
            assert!(pair(bad, 6).is_err(), "{bad}");
        }
    }
}
