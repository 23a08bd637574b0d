//! Per-bird constants that turn normalised wingbeat parameters into durations, phases and joint
//! targets. The flight scene carries one [`WingbeatConfig`] per bird.

use serde::{Deserialize, Serialize};

use super::shape::{DOWNSTROKE_FRACTION_MAX, DOWNSTROKE_FRACTION_MIN};

/// Which joint limit a spread-driven joint (elbow bend, wrist bend) reaches when the wing is fully
/// spread (spread value 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Bound {
    Lower,
    Upper,
}

/// Mapping of the normalised timing parameters and the wing-linkage rules of one bird.
///
/// Left and right wings use the same rules: the right wing's joints are assumed to mirror the
/// left's (mirrored axes, so that equal joint values give mirror-image poses), which is also what
/// makes equal left/right parameters a symmetric wingbeat.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WingbeatConfig {
    /// Wingbeat duration at u_T = 0, s (default 0.2). T = T_min + (T_max − T_min)·u_T.
    pub duration_min: f64,
    /// Wingbeat duration at u_T = 1, s (default 0.5).
    pub duration_max: f64,
    /// Downstroke fraction at u_d = 0 (default 0.3). d = d_min + (d_max − d_min)·u_d, then
    /// clamped to [0.05, 0.95].
    pub downstroke_min: f64,
    /// Downstroke fraction at u_d = 1 (default 0.7).
    pub downstroke_max: f64,
    /// Half-width of the blend between consecutive wingbeats as a fraction of the shorter of the
    /// two durations: t_b = blend_fraction·min(T_prev, T_cur) (default 0.1; at most 0.5).
    pub blend_fraction: f64,
    /// Limit of `elbow_*_bend` reached with the wing fully spread (default `upper`).
    pub elbow_extended: Bound,
    /// Limit of `wrist_*_bend` reached with the wing fully spread (default `upper`).
    pub wrist_extended: Bound,
    /// Fraction of the arm-twist range kept when the wing is fully folded (default 0.5); the range
    /// shrinks linearly with the fold 1 − spread.
    pub arm_twist_fold_keep: f64,
    /// Where in the arm-twist range (0 = lower limit, 1 = upper) the range shrinks to as the wing
    /// folds: the hand-depressed end (default 0, the lower limit).
    pub arm_twist_fold_toward: f64,
}

impl Default for WingbeatConfig {
    fn default() -> Self {
        Self {
            duration_min: 0.2,
            duration_max: 0.5,
            downstroke_min: 0.3,
            downstroke_max: 0.7,
            blend_fraction: 0.1,
            elbow_extended: Bound::Upper,
            wrist_extended: Bound::Upper,
            arm_twist_fold_keep: 0.5,
            arm_twist_fold_toward: 0.0,
        }
    }
}

/// A configuration value that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("wingbeat config: {0}")]
pub struct ConfigError(pub String);

impl WingbeatConfig {
    /// Checks ranges: 0 < T_min ≤ T_max, downstroke fractions within [0.05, 0.95] and ordered,
    /// blend fraction in [0, 0.5], fold keep and toward in [0, 1].
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |s: String| Err(ConfigError(s));
        if !(self.duration_min > 0.0
            && self.duration_min <= self.duration_max
            && self.duration_max.is_finite())
        {
            return err(format!(
                "need 0 < duration_min ≤ duration_max, got {} and {}",
                self.duration_min, self.duration_max
            ));
        }
        let fr = DOWNSTROKE_FRACTION_MIN..=DOWNSTROKE_FRACTION_MAX;
        if !(fr.contains(&self.downstroke_min)
            && fr.contains(&self.downstroke_max)
            && self.downstroke_min <= self.downstroke_max)
        {
            return err(format!(
                "need {DOWNSTROKE_FRACTION_MIN} ≤ downstroke_min ≤ downstroke_max ≤ \
                 {DOWNSTROKE_FRACTION_MAX}, got {} and {}",
                self.downstroke_min, self.downstroke_max
            ));
        }
        if !(0.0..=0.5).contains(&self.blend_fraction) {
            return err(format!(
                "blend_fraction must be in [0, 0.5], got {}",
                self.blend_fraction
            ));
        }
        for (name, v) in [
            ("arm_twist_fold_keep", self.arm_twist_fold_keep),
            ("arm_twist_fold_toward", self.arm_twist_fold_toward),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return err(format!("{name} must be in [0, 1], got {v}"));
            }
        }
        Ok(())
    }

    /// Wingbeat duration T (s) of the normalised u_T.
    pub fn duration(&self, u_t: f64) -> f64 {
        self.duration_min + (self.duration_max - self.duration_min) * u_t
    }

    /// Downstroke fraction d of the normalised u_d (clamped to [0.05, 0.95]).
    pub fn downstroke_fraction(&self, u_d: f64) -> f64 {
        (self.downstroke_min + (self.downstroke_max - self.downstroke_min) * u_d)
            .clamp(DOWNSTROKE_FRACTION_MIN, DOWNSTROKE_FRACTION_MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_as_documented() {
        let c = WingbeatConfig::default();
        assert_eq!((c.duration_min, c.duration_max), (0.2, 0.5));
        assert_eq!((c.downstroke_min, c.downstroke_max), (0.3, 0.7));
        assert_eq!(c.blend_fraction, 0.1);
        assert_eq!(
            (c.elbow_extended, c.wrist_extended),
            (Bound::Upper, Bound::Upper)
        );
        assert_eq!((c.arm_twist_fold_keep, c.arm_twist_fold_toward), (0.5, 0.0));
        c.validate().unwrap();
        let parsed: WingbeatConfig = toml::from_str("").unwrap();
        assert_eq!(parsed, c);
        assert!((c.duration(0.5) - 0.35).abs() < 1e-15);
        assert!((c.downstroke_fraction(0.5) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn parse_and_reject() {
        let c: WingbeatConfig =
            toml::from_str("duration_min = 0.05\nduration_max = 0.09\nelbow_extended = \"lower\"")
                .unwrap();
        assert_eq!(c.elbow_extended, Bound::Lower);
        assert!(toml::from_str::<WingbeatConfig>("durations = 1").is_err());
        let bad = WingbeatConfig {
            duration_min: 0.6,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
    }
}
