//! Stage `aero`, one segment: quasi-steady lift and drag of a flat segment in a relative wind
//! (Wu & Popović 2003 §4.4; PHYSICS.md A5).
//!
//! Sign convention. `n` is the segment's unit normal on its upper (suction, dorsal) side and
//! `v` the velocity of the air relative to the segment. α > 0 when v·n > 0: the air comes from the
//! −n side and hits the lower face, and lift (c_l > 0) points toward +n. For a bird with z up and
//! n = +z, flying nose-up gives α > 0 and upward lift.
//!
//! Forces: f_L = ½ c_l(α) ρ s a |v|² l, f_D = ½ c_d(α) ρ s a |v|² d, with d = v/|v| and l the unit
//! vector ⟂ d in the plane of d and n that has l·n ≥ 0 for |α| < 90° (l = d rotated by +90°
//! toward n). They are written without dividing by |v| — f = ½ρsa·|v|·(c_l·|v|l + c_d·v) — so
//! still air gives exactly zero and no NaN.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::polar::Polar;
use crate::reference::Real;
use crate::reference::mechanism::real;

/// How the angle of attack is measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AlphaMode {
    /// Wu & Popović: α = atan2(v_n, |v_t|) ∈ [−90°, 90°], v_t the whole tangential part (spanwise
    /// flow included), |v| the full airspeed, d = v/|v|. The lift direction is undefined at normal
    /// incidence (v ∥ n); there l is scaled smoothly to zero within ε = 10⁻³ rad of the normal
    /// (l = (|v_t| n − v_n v_t / max(|v_t|, ε|v|)) / |v|), so the force stays continuous.
    #[default]
    Tangent,
    /// Strip theory (Wavre 2018 "projected in the plane of the chord line", Rashid 1995): the
    /// spanwise component is discarded, v' = v_n n + v_c c with c the chord direction (unit,
    /// ⟂ n, leading → trailing edge); α = atan2(v_n, v_c) ∈ [−180°, 180°] tells flow over the
    /// trailing edge (|α| > 90°) apart; d = v'/|v'|, l = (v_c n − v_n c)/|v'|; dynamic pressure
    /// from |v'|. Smooth everywhere except the polar's own wrap at ±180°.
    Chord,
}

/// Lift and drag on one segment, world frame, N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiftDrag<T: Real> {
    pub lift: Vector3<T>,
    pub drag: Vector3<T>,
    /// Angle of attack, rad.
    pub alpha: T,
}

impl<T: Real> LiftDrag<T> {
    /// f_L + f_D.
    #[inline]
    pub fn total(&self) -> Vector3<T> {
        self.lift + self.drag
    }
}

/// Angular window (rad) near normal incidence over which [`AlphaMode::Tangent`] fades the lift
/// direction to zero.
pub const NORMAL_INCIDENCE_EPS: f64 = 1e-3;

/// Lift and drag of a segment.
///
/// - `v`: air velocity relative to the segment (wind − segment velocity), m/s;
/// - `n`: unit normal (upper side); `chord`: unit chord direction, ⟂ n, leading → trailing edge
///   (used by [`AlphaMode::Chord`] only); all in the same frame, which the forces are returned in;
/// - `half_rho_sa`: ½ ρ s a (kg/m), ρ air density, s overlap scale, a area.
#[inline]
pub fn segment_lift_drag<T: Real>(
    v: &Vector3<T>,
    n: &Vector3<T>,
    chord: &Vector3<T>,
    mode: AlphaMode,
    half_rho_sa: T,
    polar: &Polar<T>,
) -> LiftDrag<T> {
    let vn = v.dot(n);
    match mode {
        AlphaMode::Tangent => {
            // α = atan(v_n / |v_t|)
            let vt = v - n * vn;
            let ut = vt.norm();
            let speed = v.norm();
            let alpha = vn.atan2(ut);
            let (cl, cd) = polar.eval(alpha);
            let tiny = real::<T>(1e-30);
            let t_hat = vt / ut.max(speed * real(NORMAL_INCIDENCE_EPS)).max(tiny);
            // |v|·l = |v_t| n − v_n t̂
            let vl = n * ut - t_hat * vn;
            let q = half_rho_sa * speed;
            LiftDrag {
                lift: vl * (q * cl),
                drag: v * (q * cd),
                alpha,
            }
        }
        AlphaMode::Chord => {
            let vc = v.dot(chord);
            let speed = (vn * vn + vc * vc).sqrt();
            let alpha = vn.atan2(vc);
            let (cl, cd) = polar.eval(alpha);
            let q = half_rho_sa * speed;
            // |v'|·l = v_c n − v_n c,  |v'|·d = v_n n + v_c c
            let vl = n * vc - chord * vn;
            let vd = n * vn + chord * vc;
            LiftDrag {
                lift: vl * (q * cl),
                drag: vd * (q * cd),
                alpha,
            }
        }
    }
}
