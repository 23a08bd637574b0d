//! Blending of consecutive wingbeats (Wu & Popović 2003, §4.3).
//!
//! Around a transition at t_i both wingbeats' desired curves are extended cyclically (each
//! wingbeat is periodic in its own duration) and mixed over [t_i − t_b, t_i + t_b] with the C¹
//! weight w = S((t − t_i + t_b) / 2t_b), S(s) = 3s² − 2s³:
//!
//!   q̂ = (1 − w)·q̂_prev + w·q̂_cur,   q̂̇ = (1 − w)·q̂̇_prev + w·q̂̇_cur + ẇ·(q̂_cur − q̂_prev).
//!
//! w = 0 before the window and 1 after it, with ẇ = 0 at both edges, so the blended target is C¹
//! wherever both wingbeats' curves are.

use super::shape::smoothstep;
use crate::reference::Real;
use crate::reference::mechanism::real;

/// Weight w(t) of the current wingbeat and dw/dt (1/s) for a transition at `t_i` with half-width
/// `t_b` (s). t_b = 0 gives a hard switch at t_i (w = 1 from t_i on, ẇ = 0).
#[inline]
pub fn blend_weight<T: Real>(t: T, t_i: T, t_b: T) -> (T, T) {
    if t_b > T::zero() {
        let inv = T::one() / (real::<T>(2.0) * t_b);
        let (w, dw) = smoothstep((t - t_i + t_b) * inv);
        (w, dw * inv)
    } else {
        let w = if t >= t_i { T::one() } else { T::zero() };
        (w, T::zero())
    }
}

/// Blends (value, rate) pairs of the previous (`a`) and the current (`b`) wingbeat with weight
/// (w, ẇ) from [`blend_weight`].
#[inline]
pub fn blend<T: Real>(w: (T, T), a: (T, T), b: (T, T)) -> (T, T) {
    let (w, dw) = w;
    let one_w = T::one() - w;
    (
        one_w * a.0 + w * b.0,
        one_w * a.1 + w * b.1 + dw * (b.0 - a.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_edges() {
        let (t_i, t_b) = (1.0, 0.1);
        assert_eq!(blend_weight(0.85, t_i, t_b), (0.0, 0.0));
        assert_eq!(blend_weight(1.15, t_i, t_b), (1.0, 0.0));
        let (w, dw): (f64, f64) = blend_weight(1.0, t_i, t_b);
        assert!((w - 0.5).abs() < 1e-15 && (dw - 1.5 / 0.2).abs() < 1e-12);
        assert_eq!(blend_weight(0.99, 1.0, 0.0), (0.0, 0.0));
        assert_eq!(blend_weight(1.0, 1.0, 0.0), (1.0, 0.0));
    }
}
