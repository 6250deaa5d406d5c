//! Strict parsing of numeric command-line values: every number is checked where it is parsed
//! (finite, in its range, its count) and a refusal names the flag, the text and the bound.
//! The scalar parsers are clap `value_parser`s; the bounds are listed in README, "Errors and
//! limits".

use flexjoint_codegen::text::escape_line;

/// A numeric flag value that cannot be used, naming the flag and the text given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FlagError {
    #[error("{flag}: `{word}` is not a number")]
    NotANumber { flag: String, word: String },
    #[error("{flag}: `{word}` is not finite")]
    NotFinite { flag: String, word: String },
    #[error("{flag}: `{word}` {bound}")]
    OutOfRange {
        flag: String,
        word: String,
        bound: &'static str,
    },
    #[error("{flag} has {got} value(s); expected {expected} ({what})")]
    Count {
        flag: String,
        got: usize,
        expected: usize,
        what: String,
    },
    #[error("--pair {text}: two different joint numbers from 1 to {joints}")]
    Pair { text: String, joints: usize },
    #[error("--range {text}: {reason}")]
    Range { text: String, reason: String },
}

/// The most values a list flag (`--omega`) takes (Linux caps one argument at 128 KiB).
pub const MAX_LIST_VALUES: usize = 10_000;

fn word(text: &str) -> String {
    escape_line(text.trim()).into_owned()
}

/// One finite number.
pub fn number(flag: &str, text: &str) -> Result<f64, FlagError> {
    let w = text.trim();
    let v: f64 = w.parse().map_err(|_| FlagError::NotANumber {
        flag: flag.into(),
        word: word(w),
    })?;
    if !v.is_finite() {
        return Err(FlagError::NotFinite {
            flag: flag.into(),
            word: word(w),
        });
    }
    Ok(v)
}

/// A comma-separated list of exactly `n` finite numbers, `what` saying what they are
/// ("one per joint").
pub fn list_of(flag: &str, text: &str, n: usize, what: &str) -> Result<Vec<f64>, FlagError> {
    let got = text.split(',').count();
    if got != n {
        return Err(FlagError::Count {
            flag: flag.into(),
            got,
            expected: n,
            what: what.into(),
        });
    }
    text.split(',').map(|w| number(flag, w)).collect()
}

/// A comma-separated list of exactly `n` finite numbers, one per joint of an `n`-joint robot.
pub fn list(flag: &str, text: &str, n: usize) -> Result<Vec<f64>, FlagError> {
    list_of(flag, text, n, &format!("one per joint; the robot has {n}"))
}

/// A list of 1 to [`MAX_LIST_VALUES`] finite numbers, each accepted by `check`.
pub fn free_list(flag: &str, text: &str, check: fn(f64) -> bool, bound: &'static str) -> Result<Vec<f64>, FlagError> {
    let got = text.split(',').count();
    if got > MAX_LIST_VALUES {
        return Err(FlagError::Count {
            flag: flag.into(),
            got,
            expected: MAX_LIST_VALUES,
            what: "at most".into(),
        });
    }
    text.split(',')
        .map(|w| {
            let v = number(flag, w)?;
            if check(v) {
                Ok(v)
            } else {
                Err(FlagError::OutOfRange {
                    flag: flag.into(),
                    word: word(w),
                    bound,
                })
            }
        })
        .collect()
}

/// `--pair I,J`: two different 1-based joint numbers of an `n`-joint robot, as 0-based
/// `(i, j)` with i < j.
pub fn pair(text: &str, n: usize) -> Result<(usize, usize), FlagError> {
    let v = list_of("--pair", text, 2, "two joint numbers, 1-based")?;
    let ok = |x: f64| x.fract() == 0.0 && x >= 1.0 && x <= n as f64;
    if !(ok(v[0]) && ok(v[1]) && v[0] != v[1]) {
        return Err(FlagError::Pair {
            text: word(text),
            joints: n,
        });
    }
    let (a, b) = (v[0] as usize - 1, v[1] as usize - 1);
    Ok((a.min(b), a.max(b)))
}

// ---------------------------------------------------------------- clap value parsers
// clap names the flag and the value in its message: "invalid value 'nan' for '--payload
// <PAYLOAD>': not a finite number".

/// Why clap refused a flag value (it prefixes the flag and the value).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValueError {
    #[error("not a number")]
    NotANumber,
    #[error("not a finite number")]
    NotFinite,
    #[error("not a whole number ≥ 0")]
    NotACount,
    #[error("{0}")]
    Bound(&'static str),
    #[error("at most {0}")]
    AtMost(usize),
    #[error("at least {0} and at most {1}")]
    Between(usize, usize),
}

fn parse_finite(s: &str) -> Result<f64, ValueError> {
    let v: f64 = s.trim().parse().map_err(|_| ValueError::NotANumber)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ValueError::NotFinite)
    }
}

/// The largest magnitude of a physical flag value (as the loader's bound on a description).
pub const MAX_MAGNITUDE: f64 = 1e12;

fn in_range(s: &str, ok: impl Fn(f64) -> bool, bound: &'static str) -> Result<f64, ValueError> {
    let v = parse_finite(s)?;
    if ok(v) { Ok(v) } else { Err(ValueError::Bound(bound)) }
}

/// A finite number ≥ 0 and ≤ 1e12 (a mass, a noise level, a torque).
pub fn non_negative(s: &str) -> Result<f64, ValueError> {
    in_range(s, |v| (0.0..=MAX_MAGNITUDE).contains(&v), "must be ≥ 0 and ≤ 1e12")
}

/// A finite number > 0 and ≤ 1e12 (a duration, a rate).
pub fn positive(s: &str) -> Result<f64, ValueError> {
    in_range(s, |v| v > 0.0 && v <= MAX_MAGNITUDE, "must be > 0 and ≤ 1e12")
}

/// A frequency of a log grid [rad/s]: finite and > 0.
pub fn frequency(s: &str) -> Result<f64, ValueError> {
    in_range(s, |v| v > 0.0, "must be > 0 rad/s")
}

/// `--period` of the study: a control period in [MIN_PERIOD, MAX_PERIOD] s.
pub fn study_period(s: &str) -> Result<f64, ValueError> {
    use flexjoint_study::{MAX_PERIOD, MIN_PERIOD};
    in_range(
        s,
        |v| (MIN_PERIOD..=MAX_PERIOD).contains(&v),
        "a control period in [1e-5, 0.1] s (the 20 s nonlinear run is then at most 2 000 000 periods)",
    )
}

/// `--seconds` of bench: a budget in (0, 3600] s.
pub fn bench_seconds(s: &str) -> Result<f64, ValueError> {
    in_range(s, |v| v > 0.0 && v <= 3600.0, "a time budget in (0, 3600] s")
}

fn count(s: &str, max: usize) -> Result<usize, ValueError> {
    let v: u128 = s.trim().parse().map_err(|_| ValueError::NotACount)?;
    usize::try_from(v)
        .ok()
        .filter(|&v| v <= max)
        .ok_or(ValueError::AtMost(max))
}

/// `--samples`: 0 to MAX_SAMPLES perturbed plants.
pub fn samples(s: &str) -> Result<usize, ValueError> {
    count(s, flexjoint_study::robustness::MAX_SAMPLES)
}

/// `--sweep-points`: 0 to MAX_SWEEP_POINTS points per sweep.
pub fn sweep_points(s: &str) -> Result<usize, ValueError> {
    count(s, flexjoint_study::robustness::MAX_SWEEP_POINTS)
}

/// `--points` of analyze: 2 to MAX_GRID_POINTS.
pub fn grid_points(s: &str) -> Result<usize, ValueError> {
    let max = flexjoint_runtime::metrics::MAX_GRID_POINTS;
    match count(s, max)? {
        v if v >= 2 => Ok(v),
        _ => Err(ValueError::Between(2, max)),
    }
}

#[cfg(test)]
mod tests {
    use super::{list, pair, samples, study_period};

    #[test]
    fn parses_and_rejects() {
        assert_eq!(list("--q", "0.5, -1,2e-3", 3), Ok(vec![0.5, -1.0, 0.002]));
        let text = |r: Result<Vec<f64>, super::FlagError>| r.unwrap_err().to_string();
        assert_eq!(text(list("--q", "1,x", 2)), "--q: `x` is not a number");
        assert_eq!(text(list("--q", "1,inf", 2)), "--q: `inf` is not finite");
        assert_eq!(
            text(list("--qd", "1,2,3", 2)),
            "--qd has 3 value(s); expected 2 (one per joint; the robot has 2)"
        );
        assert_eq!(text(list("--q", "", 1)), "--q: `` is not a number");
        assert_eq!(pair("3,2", 6), Ok((1, 2)));
        for bad in ["1,1", "0,2", "2,7", "1.5,2"] {
            assert!(pair(bad, 6).is_err(), "{bad}");
        }
        // The count of a pair is two joint numbers, whatever the robot's joint count.
        assert_eq!(
            pair("1,2,3", 4).unwrap_err().to_string(),
            "--pair has 3 value(s); expected 2 (two joint numbers, 1-based)"
        );
        assert!(samples("18446744073709551615").is_err());
        assert!(samples("100001").is_err());
        assert_eq!(samples("100000"), Ok(100_000));
        assert!(study_period("1e-8").is_err() && study_period("0").is_err() && study_period("nan").is_err());
        assert_eq!(study_period("1e-5"), Ok(1e-5));
    }
}
