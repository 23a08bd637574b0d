//! A time-integration scheme, integrator and Δt, as one value: `INTEGRATOR:DT` on the command
//! line and in scene files (e.g. `rk4:0.002`), used to score candidates with a cheaper scheme
//! than a flight's own (`wingfarm screen`, `[optimize] screen`). A third field, `:held`
//! (`rk4:0.001:held`), evaluates the aerodynamic forces and feather equilibria once per step, at
//! its first stage, and holds them over the other stages (the flight layer applies it; issue 12
//! item 2).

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
    /// Aerodynamics held over the step: the aerodynamic body forces and torques (in each body's
    /// frame) and the feather equilibria of the step's first derivative evaluation are reused by
    /// its later ones, instead of being evaluated at each. Exact for Euler (one stage).
    pub aero_held: bool,
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self.integrator {
            Integrator::Euler => "euler",
            Integrator::Rk2 => "rk2",
            Integrator::Rk4 => "rk4",
        };
        write!(f, "{name}:{}", self.dt)?;
        if self.aero_held {
            write!(f, ":held")?;
        }
        Ok(())
    }
}

impl FromStr for Scheme {
    type Err = String;

    /// `INTEGRATOR:DT[:held]`, e.g. `rk4:0.002`, `euler:0.0005` or `rk4:0.001:held` (DT in s,
    /// finite and positive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (name, rest) = s
            .split_once(':')
            .ok_or_else(|| format!("'{s}': expected INTEGRATOR:DT, e.g. rk4:0.002"))?;
        let (dt, aero_held) = match rest.split_once(':') {
            None => (rest, false),
            Some((dt, "held")) => (dt, true),
            Some((_, other)) => {
                return Err(format!(
                    "'{other}': after INTEGRATOR:DT only ':held' may follow (aerodynamics held \
                     over the step)"
                ));
            }
        };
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
        Ok(Self {
            integrator,
            dt,
            aero_held,
        })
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
        assert!(!s.aero_held);
        assert_eq!("Euler:5e-4".parse::<Scheme>().unwrap().dt, 0.0005);
        let h: Scheme = "rk4:0.001:held".parse().unwrap();
        assert_eq!(
            (h.integrator, h.dt, h.aero_held),
            (Integrator::Rk4, 0.001, true)
        );
        assert_eq!(h.to_string(), "rk4:0.001:held");
        for bad in [
            "rk4",
            "rk3:0.001",
            "euler:x",
            "rk4:0",
            "rk4:-1",
            "rk4:inf",
            "rk4:0.001:hold",
            "rk4:0.001:held:x",
        ] {
            assert!(bad.parse::<Scheme>().is_err(), "{bad}");
        }
    }
}
