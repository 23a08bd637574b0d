//! The wingbeat parameter vector u (Wu & Popović 2003, Table 1): 27 values normalised to [0, 1].
//!
//! Index order (fixed; files, batches and the GPU layout use it):
//! - 0..10 left wing, 10..20 right wing, each side in the order
//!   dihedral ↑ ↓, sweep ↑ ↓, arm twist ↑ ↓, forearm twist ↑ ↓, spread ↑ ↓
//!   (↑ = upstroke value u^u, ↓ = downstroke value u^d);
//! - 20 tail bend ↑, 21 tail bend ↓, 22 tail twist, 23 tail spread, 24 duration u_T,
//!   25 downstroke fraction u_d1 (g1-driven DOFs), 26 downstroke fraction u_d2 (g2-driven DOFs).
//!
//! Names (for files) are `<dof>_<side>_<stroke>` per wing (`dihedral_l_up`, `spread_r_down`, …) and
//! `tail_bend_up`, `tail_bend_down`, `tail_twist`, `tail_spread`, `duration`, `downstroke_1`,
//! `downstroke_2`. A params file is a TOML table of exactly these 27 names (unknown or missing
//! names are errors, values must be finite and in [0, 1]).

use std::fmt;

use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Number of wingbeat parameters.
pub const N_PARAMS: usize = 27;
/// Number of parameters per wing side.
pub const N_PER_SIDE: usize = 10;

/// A wing side. `Left` is body +y.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left = 0,
    Right = 1,
}

/// The wing DOF groups that have per-side upstroke/downstroke values, in index order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WingDof {
    Dihedral = 0,
    Sweep = 1,
    ArmTwist = 2,
    ForearmTwist = 3,
    Spread = 4,
}

/// Upstroke (u^u) or downstroke (u^d) value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stroke {
    Up = 0,
    Down = 1,
}

/// Index of a per-side wing parameter: `10·side + 2·dof + stroke`.
pub const fn wing_index(side: Side, dof: WingDof, stroke: Stroke) -> usize {
    N_PER_SIDE * side as usize + 2 * dof as usize + stroke as usize
}

pub const DIHEDRAL_L_UP: usize = wing_index(Side::Left, WingDof::Dihedral, Stroke::Up);
pub const DIHEDRAL_L_DOWN: usize = wing_index(Side::Left, WingDof::Dihedral, Stroke::Down);
pub const SWEEP_L_UP: usize = wing_index(Side::Left, WingDof::Sweep, Stroke::Up);
pub const SWEEP_L_DOWN: usize = wing_index(Side::Left, WingDof::Sweep, Stroke::Down);
pub const ARM_TWIST_L_UP: usize = wing_index(Side::Left, WingDof::ArmTwist, Stroke::Up);
pub const ARM_TWIST_L_DOWN: usize = wing_index(Side::Left, WingDof::ArmTwist, Stroke::Down);
pub const FOREARM_TWIST_L_UP: usize = wing_index(Side::Left, WingDof::ForearmTwist, Stroke::Up);
pub const FOREARM_TWIST_L_DOWN: usize = wing_index(Side::Left, WingDof::ForearmTwist, Stroke::Down);
pub const SPREAD_L_UP: usize = wing_index(Side::Left, WingDof::Spread, Stroke::Up);
pub const SPREAD_L_DOWN: usize = wing_index(Side::Left, WingDof::Spread, Stroke::Down);
pub const DIHEDRAL_R_UP: usize = wing_index(Side::Right, WingDof::Dihedral, Stroke::Up);
pub const DIHEDRAL_R_DOWN: usize = wing_index(Side::Right, WingDof::Dihedral, Stroke::Down);
pub const SWEEP_R_UP: usize = wing_index(Side::Right, WingDof::Sweep, Stroke::Up);
pub const SWEEP_R_DOWN: usize = wing_index(Side::Right, WingDof::Sweep, Stroke::Down);
pub const ARM_TWIST_R_UP: usize = wing_index(Side::Right, WingDof::ArmTwist, Stroke::Up);
pub const ARM_TWIST_R_DOWN: usize = wing_index(Side::Right, WingDof::ArmTwist, Stroke::Down);
pub const FOREARM_TWIST_R_UP: usize = wing_index(Side::Right, WingDof::ForearmTwist, Stroke::Up);
pub const FOREARM_TWIST_R_DOWN: usize =
    wing_index(Side::Right, WingDof::ForearmTwist, Stroke::Down);
pub const SPREAD_R_UP: usize = wing_index(Side::Right, WingDof::Spread, Stroke::Up);
pub const SPREAD_R_DOWN: usize = wing_index(Side::Right, WingDof::Spread, Stroke::Down);
pub const TAIL_BEND_UP: usize = 20;
pub const TAIL_BEND_DOWN: usize = 21;
pub const TAIL_TWIST: usize = 22;
pub const TAIL_SPREAD: usize = 23;
pub const DURATION: usize = 24;
pub const DOWNSTROKE_1: usize = 25;
pub const DOWNSTROKE_2: usize = 26;

const NAMES: [&str; N_PARAMS] = [
    "dihedral_l_up",
    "dihedral_l_down",
    "sweep_l_up",
    "sweep_l_down",
    "arm_twist_l_up",
    "arm_twist_l_down",
    "forearm_twist_l_up",
    "forearm_twist_l_down",
    "spread_l_up",
    "spread_l_down",
    "dihedral_r_up",
    "dihedral_r_down",
    "sweep_r_up",
    "sweep_r_down",
    "arm_twist_r_up",
    "arm_twist_r_down",
    "forearm_twist_r_up",
    "forearm_twist_r_down",
    "spread_r_up",
    "spread_r_down",
    "tail_bend_up",
    "tail_bend_down",
    "tail_twist",
    "tail_spread",
    "duration",
    "downstroke_1",
    "downstroke_2",
];

/// Errors of the parameter vector and its files.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamsError {
    #[error("wingbeat parameters: expected {N_PARAMS} values, got {0}")]
    Count(usize),
    #[error("wingbeat parameter `{name}` = {value} is outside [0, 1]")]
    Range { name: &'static str, value: f64 },
    #[error("unknown wingbeat parameter `{0}` (expected one of: {names})", names = NAMES.join(", "))]
    Unknown(String),
    #[error("wingbeat parameter `{0}` is missing")]
    Missing(&'static str),
    #[error("wingbeat parameter `{0}` is given twice")]
    Duplicate(&'static str),
}

/// The 27 normalised wingbeat parameters (see the module docs for the index order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WingbeatParams {
    /// Values in index order, each in [0, 1].
    pub values: [f64; N_PARAMS],
}

impl Default for WingbeatParams {
    /// Every parameter at the middle of its range (0.5).
    fn default() -> Self {
        Self::neutral()
    }
}

impl WingbeatParams {
    /// Every parameter 0.5.
    pub fn neutral() -> Self {
        Self {
            values: [0.5; N_PARAMS],
        }
    }

    /// Parameter names in index order.
    pub fn names() -> [&'static str; N_PARAMS] {
        NAMES
    }

    /// Index of a parameter name.
    pub fn index_of(name: &str) -> Option<usize> {
        NAMES.iter().position(|n| *n == name)
    }

    /// The values in index order.
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }

    /// Mutable values in index order (not validated; see [`WingbeatParams::validate`]).
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// From 27 values in index order; every value must be finite and in [0, 1].
    pub fn from_slice(values: &[f64]) -> Result<Self, ParamsError> {
        let values: [f64; N_PARAMS] = values
            .try_into()
            .map_err(|_| ParamsError::Count(values.len()))?;
        let p = Self { values };
        p.validate()?;
        Ok(p)
    }

    /// Checks that every value is finite and in [0, 1].
    pub fn validate(&self) -> Result<(), ParamsError> {
        for (i, &value) in self.values.iter().enumerate() {
            if !(0.0..=1.0).contains(&value) {
                return Err(ParamsError::Range {
                    name: NAMES[i],
                    value,
                });
            }
        }
        Ok(())
    }

    /// A copy with every value clamped to [0, 1] (NaN becomes 0.5).
    pub fn clamped(&self) -> Self {
        let mut p = *self;
        for x in &mut p.values {
            *x = if x.is_nan() { 0.5 } else { x.clamp(0.0, 1.0) };
        }
        p
    }

    /// The per-side wing parameter.
    pub fn wing(&self, side: Side, dof: WingDof, stroke: Stroke) -> f64 {
        self.values[wing_index(side, dof, stroke)]
    }

    /// Parses a params TOML document: a flat table of the 27 names.
    pub fn from_toml_str(s: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(s)
    }

    /// Writes the params as a flat TOML table in index order.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a flat table of floats always serializes")
    }
}

impl std::ops::Index<usize> for WingbeatParams {
    type Output = f64;
    fn index(&self, i: usize) -> &f64 {
        &self.values[i]
    }
}

impl std::ops::IndexMut<usize> for WingbeatParams {
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.values[i]
    }
}

impl Serialize for WingbeatParams {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(N_PARAMS))?;
        for (name, v) in NAMES.iter().zip(&self.values) {
            m.serialize_entry(name, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for WingbeatParams {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WingbeatParams;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "a table of the {N_PARAMS} wingbeat parameters")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut values = [f64::NAN; N_PARAMS];
                let mut seen = [false; N_PARAMS];
                while let Some(key) = map.next_key::<String>()? {
                    let i = WingbeatParams::index_of(&key)
                        .ok_or_else(|| de::Error::custom(ParamsError::Unknown(key.clone())))?;
                    if seen[i] {
                        return Err(de::Error::custom(ParamsError::Duplicate(NAMES[i])));
                    }
                    seen[i] = true;
                    values[i] = map.next_value::<f64>()?;
                }
                if let Some(i) = seen.iter().position(|s| !s) {
                    return Err(de::Error::custom(ParamsError::Missing(NAMES[i])));
                }
                let p = WingbeatParams { values };
                p.validate().map_err(de::Error::custom)?;
                Ok(p)
            }
        }
        d.deserialize_map(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_order_matches_names() {
        assert_eq!(NAMES[DIHEDRAL_L_UP], "dihedral_l_up");
        assert_eq!(NAMES[SPREAD_L_DOWN], "spread_l_down");
        assert_eq!(NAMES[DIHEDRAL_R_UP], "dihedral_r_up");
        assert_eq!(NAMES[FOREARM_TWIST_R_DOWN], "forearm_twist_r_down");
        assert_eq!(NAMES[SPREAD_R_DOWN], "spread_r_down");
        assert_eq!(NAMES[TAIL_BEND_UP], "tail_bend_up");
        assert_eq!(NAMES[DOWNSTROKE_2], "downstroke_2");
        assert_eq!(SPREAD_R_DOWN + 1, TAIL_BEND_UP);
        let mut sorted = NAMES.to_vec();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), N_PARAMS, "names must be unique");
    }

    #[test]
    fn toml_round_trip_and_errors() {
        let mut p = WingbeatParams::neutral();
        for (i, x) in p.values.iter_mut().enumerate() {
            *x = i as f64 / 26.0;
        }
        let s = p.to_toml_string();
        assert!(s.starts_with("dihedral_l_up = 0.0"), "{s}");
        assert_eq!(WingbeatParams::from_toml_str(&s).unwrap(), p);

        let unknown = format!("{s}wingspan = 0.5\n");
        let e = WingbeatParams::from_toml_str(&unknown).unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown wingbeat parameter `wingspan`"),
            "{e}"
        );

        let missing = s.replace("tail_twist = ", "# tail_twist = ");
        let e = WingbeatParams::from_toml_str(&missing).unwrap_err();
        assert!(e.to_string().contains("`tail_twist` is missing"), "{e}");

        let out = s.replace("duration = ", "duration = 1.5 # ");
        let e = WingbeatParams::from_toml_str(&out).unwrap_err();
        assert!(e.to_string().contains("`duration` = 1.5 is outside"), "{e}");
    }

    #[test]
    fn slices_and_clamping() {
        assert_eq!(
            WingbeatParams::from_slice(&[0.5; 26]),
            Err(ParamsError::Count(26))
        );
        let mut v = [0.5; N_PARAMS];
        v[3] = -0.1;
        assert!(matches!(
            WingbeatParams::from_slice(&v),
            Err(ParamsError::Range {
                name: "sweep_l_down",
                ..
            })
        ));
        v[4] = f64::NAN;
        v[5] = 2.0;
        let c = WingbeatParams { values: v }.clamped();
        assert_eq!((c[3], c[4], c[5]), (0.0, 0.5, 1.0));
        c.validate().unwrap();
        assert_eq!(
            c.wing(Side::Left, WingDof::ArmTwist, Stroke::Down),
            c[ARM_TWIST_L_DOWN]
        );
    }
}
