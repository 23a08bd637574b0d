//! Wind: a uniform velocity of the air plus gusts (Wu & Popović §7: the eagle blown off its path
//! by a gust and recovering). Spatially uniform; enters the aerodynamics through the relative
//! air velocity v = wind − segment velocity.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::AeroError;
use crate::reference::Real;
use crate::reference::mechanism::real;

/// Wind as written in a scene file (world frame, m/s, s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Steady wind velocity, world frame, m/s (default 0: still air).
    #[serde(default)]
    pub uniform: [f64; 3],
    /// Gusts added on top of the steady wind (default none).
    #[serde(default)]
    pub gusts: Vec<GustSpec>,
}

/// A gust: velocity `velocity` × envelope e(t), with e = 0 outside [start, start + duration],
/// rising from 0 to 1 over the first `ramp` seconds and falling back over the last `ramp`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustSpec {
    /// Start time, s.
    pub start: f64,
    /// Total duration including both ramps, s (≥ 2·ramp).
    pub duration: f64,
    /// Gust velocity at full strength, world frame, m/s.
    pub velocity: [f64; 3],
    /// Ramp time at each end, s (default 0: a step).
    #[serde(default)]
    pub ramp: f64,
    /// Shape of the ramps (default `smooth`).
    #[serde(default)]
    pub shape: RampShape,
}

/// Ramp shape of a gust envelope.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RampShape {
    /// e = s (C⁰).
    Linear,
    /// Smoothstep e = 3s² − 2s³ (C¹).
    #[default]
    Smooth,
}

/// Compiled gust.
#[derive(Clone, Debug, PartialEq)]
pub struct Gust<T: Real> {
    pub start: T,
    pub end: T,
    /// 1/ramp, 1/s (10⁹ for a step).
    pub inv_ramp: T,
    pub velocity: Vector3<T>,
    pub smooth: bool,
}

/// Compiled wind.
#[derive(Clone, Debug, PartialEq)]
pub struct Wind<T: Real> {
    pub uniform: Vector3<T>,
    pub gusts: Vec<Gust<T>>,
}

impl<T: Real> Wind<T> {
    /// Still air.
    pub fn still() -> Self {
        Self {
            uniform: Vector3::zeros(),
            gusts: Vec::new(),
        }
    }

    /// Steady uniform wind, m/s.
    pub fn uniform(v: Vector3<T>) -> Self {
        Self {
            uniform: v,
            gusts: Vec::new(),
        }
    }

    /// Wind velocity at time t, world frame, m/s.
    #[inline]
    pub fn velocity(&self, t: T) -> Vector3<T> {
        let mut w = self.uniform;
        for g in &self.gusts {
            w += g.velocity * g.envelope(t);
        }
        w
    }
}

impl<T: Real> Gust<T> {
    /// Envelope e(t) ∈ [0, 1].
    #[inline]
    pub fn envelope(&self, t: T) -> T {
        let (zero, one) = (T::zero(), T::one());
        let up = ((t - self.start) * self.inv_ramp).max(zero).min(one);
        let down = ((self.end - t) * self.inv_ramp).max(zero).min(one);
        let s = up.min(down);
        let smooth = s * s * (real::<T>(3.0) - real::<T>(2.0) * s);
        if self.smooth { smooth } else { s }
    }
}

impl WindSpec {
    /// Validates and compiles.
    pub fn compile<T: Real>(&self) -> Result<Wind<T>, AeroError> {
        let v3 = |a: &[f64; 3]| Vector3::new(real(a[0]), real(a[1]), real(a[2]));
        let mut gusts = Vec::with_capacity(self.gusts.len());
        for (i, g) in self.gusts.iter().enumerate() {
            let finite = [g.start, g.duration, g.ramp]
                .iter()
                .chain(&g.velocity)
                .all(|x| x.is_finite());
            if !finite || g.ramp < 0.0 || g.duration < 2.0 * g.ramp || g.duration <= 0.0 {
                return Err(AeroError::InvalidWind(format!(
                    "gust {i}: need finite values, duration > 0, ramp ≥ 0 and duration ≥ 2·ramp"
                )));
            }
            gusts.push(Gust {
                start: real(g.start),
                end: real(g.start + g.duration),
                inv_ramp: real(1.0 / g.ramp.max(1e-9)),
                velocity: v3(&g.velocity),
                smooth: g.shape == RampShape::Smooth,
            });
        }
        if !self.uniform.iter().all(|x| x.is_finite()) {
            return Err(AeroError::InvalidWind("uniform wind must be finite".into()));
        }
        Ok(Wind {
            uniform: v3(&self.uniform),
            gusts,
        })
    }
}
