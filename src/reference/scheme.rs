//! A time-integration scheme, integrator and Δt, as one value: `INTEGRATOR:DT` on the command
//! line and in scene files (e.g. `rk4:0.002`), used to score candidates with a cheaper scheme
//! than a flight's own (`wingfarm screen`, `[optimize] screen`).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::Integrator;

/// A time-integration scheme: integrator and time step Δt (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scheme {
    pub integrator: Integrator,
    /// Δt, s.
    pub dt: f64,
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self.integrator {
            Integrator::Euler => "euler",
            Integrator::Rk2 => "rk2",
            Integrator::Rk4 => "rk4",
        };
        write!(f, "{name}:{}", self.dt)
    }
}

impl FromStr for Scheme {
    type Err = String;

    /// `INTEGRATOR:DT`, e.g. `rk4:0.002` or `euler:0.0005` (DT in s, finite and positive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (name, dt) = s
            .split_once(':')
            .ok_or_else(|| format!("'{s}': expected INTEGRATOR:DT, e.g. rk4:0.002"))?;
        let integrator = match name.trim().to_ascii_lowercase().as_str() {
            "euler" => Integrator::Euler,
            "rk2" => Integrator::Rk2,
            "rk4" => Integrator::Rk4,
            other => return Err(format!("'{other}': the integrator is euler, rk2 or rk4")),
        };
        let dt: f64 = dt
            .trim()
            .parse()
            .map_err(|_| format!("'{dt}': the time step is a number of seconds"))?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!("{dt}: the time step must be positive"));
        }
        Ok(Self { integrator, dt })
    }
}

impl Serialize for Scheme {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Scheme {
    /// From its `INTEGRATOR:DT` string.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemes_parse_and_print() {
        let s: Scheme = "rk4:0.002".parse().unwrap();
        assert_eq!((s.integrator, s.dt), (Integrator::Rk4, 0.002));
        assert_eq!(s.to_string(), "rk4:0.002");
        assert_eq!("Euler:5e-4".parse::<Scheme>().unwrap().dt, 0.0005);
        for bad in ["rk4", "rk3:0.001", "euler:x", "rk4:0", "rk4:-1", "rk4:inf"] {
            assert!(bad.parse::<Scheme>().is_err(), "{bad}");
        }
    }
}
