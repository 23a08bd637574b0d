//! Parsers of option values, applied by clap while it reads the command line: a value they
//! refuse is a malformed command line (exit 2, the option and the value named in clap's message),
//! caught before any file is read or written.

/// A finite number of seconds.
fn seconds(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|e| format!("not a number: {e}"))?;
    if !x.is_finite() {
        return Err("must be finite".into());
    }
    Ok(x)
}

/// A duration or time step, s: finite and > 0.
pub fn positive_seconds(s: &str) -> Result<f64, String> {
    let x = seconds(s)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(format!("must be > 0 s, got {x}"))
    }
}

/// A duration, s: finite and ≥ 0.
pub fn non_negative_seconds(s: &str) -> Result<f64, String> {
    let x = seconds(s)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("must be ≥ 0 s, got {x}"))
    }
}

/// A count of at least 1 (wingbeats, candidates, repeats).
pub fn at_least_one(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|e| format!("not a whole number ≥ 1: {e}"))?;
    if n >= 1 {
        Ok(n)
    } else {
        Err("must be at least 1".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_seconds_are_refused_outside_their_range() {
        assert_eq!(at_least_one("3"), Ok(3));
        assert!(at_least_one("0").unwrap_err().contains("at least 1"));
        assert!(at_least_one("-1").is_err());
        assert!(at_least_one("two").is_err());
        assert_eq!(positive_seconds("0.5"), Ok(0.5));
        assert!(positive_seconds("0").is_err());
        assert!(positive_seconds("inf").is_err());
        assert_eq!(non_negative_seconds("0"), Ok(0.0));
        assert!(non_negative_seconds("-0.1").is_err());
        assert!(non_negative_seconds("NaN").is_err());
    }
}
