//! Strict parsing of numeric command-line values.

/// A comma-separated list of exactly `n` finite numbers.
pub fn list(flag: &str, text: &str, n: usize) -> Result<Vec<f64>, String> {
    let mut out = Vec::with_capacity(n);
    for word in text.split(',') {
        let w = word.trim();
        let v: f64 = w.parse().map_err(|_| format!("{flag}: `{w}` is not a number"))?;
        if !v.is_finite() {
            return Err(format!("{flag}: `{w}` is not finite"));
        }
        out.push(v);
    }
    if out.len() != n {
        return Err(format!("{flag} has {} value(s); the robot has {n} joint(s)", out.len()));
    }
    Ok(out)
}

/// `--pair I,J`: two different 1-based joint numbers of an `n`-joint robot, as 0-based
/// `(i, j)` with i < j.
pub fn pair(text: &str, n: usize) -> Result<(usize, usize), String> {
    let v = list("--pair", text, 2)?;
    let ok = |x: f64| x.fract() == 0.0 && x >= 1.0 && x <= n as f64;
    if !(ok(v[0]) && ok(v[1]) && v[0] != v[1]) {
        return Err(format!("--pair {text}: two different joint numbers from 1 to {n}"));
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
        assert_eq!(list("--q", "1,x", 2), Err("--q: `x` is not a number".into()));
        assert_eq!(list("--q", "1,inf", 2), Err("--q: `inf` is not finite".into()));
        assert_eq!(
            list("--qd", "1,2,3", 2),
            Err("--qd has 3 value(s); the robot has 2 joint(s)".into())
        );
        assert_eq!(list("--q", "", 1), Err("--q: `` is not a number".into()));
        assert_eq!(pair("3,2", 6), Ok((1, 2)));
        for bad in ["1,1", "0,2", "2,7", "1.5,2"] {
            assert!(pair(bad, 6).is_err(), "{bad}");
        }
    }
}
