//! The merging path p′(s), v′(s) (Wu & Popović 2003, §6): leads a bird that has drifted from p
//! back onto it gradually, so that returning to the path and holding the desired speed do not
//! conflict in the objective.
//!
//! Construction, from the bird's trunk position x0 and velocity v0 at the start of a wingbeat:
//! 1. s0 = the path point closest to x0, d = |x0 − p(s0)|.
//! 2. Join point s_j = min(s0 + ℓ, L) with the look-ahead ℓ = max(distance_factor·d, min_length).
//! 3. p′ = a cubic Hermite segment from x0 (leaving along v0, or along the path tangent t(s0)
//!    when |v0| < 1e-6 m/s) to p(s_j) (arriving along t(s_j)), both end derivatives of length
//!    |p(s_j) − x0|, followed by the rest of p beyond s_j. p′ is C¹ in direction at the join.
//! 4. Speeds keep the path's magnitudes: along the Hermite part (length L_h) the speed at
//!    s′ is the path's speed at s0 + (s′/L_h)(s_j − s0); beyond the join, at s_j + (s′ − L_h).
//!    Directions are tangent to p′: v′(s′) = speed′(s′)·t′(s′).
//!
//! At the end of the path (s_j − s0 < 1e-9 m, or x0 already at p(L)) p′ is p itself.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::path::{Cubic, Path};

/// How far ahead along p the merging path rejoins it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MergeConfig {
    /// Look-ahead per metre of distance from the path (default 4).
    pub distance_factor: f64,
    /// Smallest look-ahead, m (default 1).
    pub min_length: f64,
}

impl Default for MergeConfig {
    fn default() -> Self {
        Self {
            distance_factor: 4.0,
            min_length: 1.0,
        }
    }
}

/// A merging path and where it rejoins the original.
#[derive(Clone, Debug)]
pub struct Merge {
    /// p′(s′), v′(s′), s′ from the bird's position.
    pub path: Path,
    /// s0 on the original path (closest to the bird).
    pub s_start: f64,
    /// s_j on the original path (the join).
    pub s_join: f64,
    /// Arclength of p′ at the join, m.
    pub join: f64,
}

/// Builds the merging path from trunk position `pos` (m) and velocity `vel` (m/s), world frame;
/// `hint` is passed to [`Path::closest_s`].
pub fn merging_path(
    path: &Path,
    pos: &Vector3<f64>,
    vel: &Vector3<f64>,
    hint: Option<f64>,
    cfg: &MergeConfig,
) -> Merge {
    let len = path.length();
    let s0 = path.closest_s(pos, hint);
    let d = (pos - path.position(s0)).norm();
    let look = (cfg.distance_factor * d).max(cfg.min_length);
    let s_j = (s0 + look).min(len);
    let p1 = path.position(s_j);
    let chord = (p1 - pos).norm();
    if s_j - s0 < 1e-9 || chord < 1e-9 {
        return Merge {
            path: path.clone(),
            s_start: s0,
            s_join: s0,
            join: s0,
        };
    }
    let dir0 = if vel.norm() > 1e-6 {
        vel.normalize()
    } else {
        path.tangent(s0)
    };
    let hermite = Cubic::hermite(*pos, dir0 * chord, p1, path.tangent(s_j) * chord);
    let mut segments = vec![hermite];
    // the rest of p after s_j: the tail of the segment holding s_j, then the following ones
    let u_j = path.u_of_s(s_j);
    let orig = path.segments();
    let k = (u_j.floor() as usize).min(orig.len() - 1);
    let w = u_j - k as f64;
    if 1.0 - w > 1e-9 {
        segments.push(orig[k].tail_from(w));
    }
    segments.extend_from_slice(&orig[k + 1..]);
    let mut merged = Path::from_segments(segments, Vec::new());
    let l_h = merged.s_of_u(1.0);
    // speed knots: mapped original knots (and the two ends of the Hermite part)
    let mut knots = vec![(0.0, path.speed(s0))];
    for &(s, v) in path.speed_knots() {
        if s > s0 && s < s_j {
            knots.push(((s - s0) / (s_j - s0) * l_h, v));
        }
    }
    knots.push((l_h, path.speed(s_j)));
    for &(s, v) in path.speed_knots() {
        if s > s_j {
            knots.push((l_h + (s - s_j), v));
        }
    }
    merged.set_speed_knots(knots);
    Merge {
        path: merged,
        s_start: s0,
        s_join: s_j,
        join: l_h,
    }
}
