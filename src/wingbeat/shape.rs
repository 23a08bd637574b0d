//! Composite functions g1, g2 and the phase transform h (Wu & Popović 2003, §4.1–4.2).
//!
//! Every function returns its value and its derivative with respect to its phase argument, so that
//! q̂̇ = (q^hi − q^lo)·g′(ψ)·h′(φ)·φ̇ follows by the chain rule. All are branch-light (one select
//! per piece) so that the WGSL kernels can mirror them.

use crate::reference::Real;
use crate::reference::mechanism::real;

/// Smallest and largest downstroke fraction that [`phase_transform`] accepts; values outside are
/// clamped. h is strictly monotone for every fraction in (0, 1); the clamp only bounds its
/// steepest slope (h′ ≤ 1.5/(2·0.05) − 0.5 = 14.5).
pub const DOWNSTROKE_FRACTION_MIN: f64 = 0.05;
/// See [`DOWNSTROKE_FRACTION_MIN`].
pub const DOWNSTROKE_FRACTION_MAX: f64 = 0.95;

/// Wraps a phase into [0, 2π).
#[inline]
pub fn wrap_phase<T: Real>(phi: T) -> T {
    let tau = T::two_pi();
    phi - tau * (phi / tau).floor()
}

/// Smoothstep S(s) = 3s² − 2s³ on s ∈ [0, 1] (clamped outside) and its derivative 6s(1 − s).
#[inline]
pub fn smoothstep<T: Real>(s: T) -> (T, T) {
    let s = s.clamp(T::zero(), T::one());
    let (two, three, six) = (real::<T>(2.0), real::<T>(3.0), real::<T>(6.0));
    (s * s * (three - two * s), six * s * (T::one() - s))
}

/// g1(u^u, u^d, ψ) = u^d + (u^u − u^d)(1 + cos ψ)/2 and dg1/dψ = −(u^u − u^d) sin ψ / 2.
///
/// A smooth cosine: u^u at ψ = 0 (top of the stroke, start of the downstroke), u^d at ψ = π
/// (bottom, start of the upstroke). Used for arm dihedral and tail bend.
#[inline]
pub fn g1<T: Real>(u_up: T, u_down: T, psi: T) -> (T, T) {
    let half = real::<T>(0.5);
    let a = u_up - u_down;
    let (s, c) = psi.sin_cos();
    (u_down + a * (T::one() + c) * half, -a * s * half)
}

/// g2(u^u, u^d, ψ) = u^d on ψ ∈ [0, π), u^d + (u^u − u^d)(1 − cos 2ψ)/2 on [π, 2π);
/// dg2/dψ = 0, resp. (u^u − u^d) sin 2ψ. ψ must be in [0, 2π) (see [`wrap_phase`]).
///
/// Held at u^d through the downstroke, a quick excursion to u^u at ψ = 3π/2 (mid-upstroke) and
/// back; value and slope are continuous at π and at 2π ≡ 0. Used for sweep, arm twist, forearm
/// twist and spread.
#[inline]
pub fn g2<T: Real>(u_up: T, u_down: T, psi: T) -> (T, T) {
    let half = real::<T>(0.5);
    let two = real::<T>(2.0);
    let up = if psi >= T::pi() { T::one() } else { T::zero() };
    let a = (u_up - u_down) * up;
    let (s, c) = (two * psi).sin_cos();
    (u_down + a * (T::one() - c) * half, a * s)
}

/// Phase transform h(φ; d) and h′(φ), for φ ∈ [0, 2π) and downstroke fraction d.
///
/// Conditions (§4.2): h(0) = 0, h(2πd) = π, h(2π) = 2π, h′(0) = h′(2π) = 1, monotone.
///
/// Construction: two cubic Hermite pieces, [0, 2πd] → [0, π] and [2πd, 2π] → [π, 2π], with slope
/// 1 at both ends of both pieces (so also at the joint φ = 2πd: h is C¹ there and across cycles).
/// A cubic Hermite with unit end slopes over a piece of length L and rise π is
/// `φ + (π − L)·S(s)`, S the smoothstep and s the position in the piece, so
///
///   h(φ) = φ + (π − 2πd)·S(φ / 2πd)              on [0, 2πd),
///   h(φ) = φ + (π − 2πd)·(1 − S((φ − 2πd) / 2π(1 − d)))   on [2πd, 2π).
///
/// h′ = 1 + 6s(1 − s)(π/L − 1) ≥ min(1, 1.5π/L − 0.5) > 0 since L < 2π: h is strictly monotone
/// for every d in (0, 1). By symmetry of each piece, h(πd) = π/2 and h(π(1 + d)) = 3π/2:
/// mid-downstroke and mid-upstroke sit at the middle of their pieces. d is clamped to
/// [`DOWNSTROKE_FRACTION_MIN`], [`DOWNSTROKE_FRACTION_MAX`].
#[inline]
pub fn phase_transform<T: Real>(phi: T, d: T) -> (T, T) {
    let d = d.clamp(real(DOWNSTROKE_FRACTION_MIN), real(DOWNSTROKE_FRACTION_MAX));
    let tau = T::two_pi();
    let pi = T::pi();
    let a = tau * d; // end of the downstroke piece
    let down = phi < a;
    // piece start, length, and the sign of the smoothstep term
    let (x0, len) = if down { (T::zero(), a) } else { (a, tau - a) };
    let (s, ds) = smoothstep((phi - x0) / len);
    let amp = pi - a;
    if down {
        (phi + amp * s, T::one() + amp * ds / len)
    } else {
        (phi + amp * (T::one() - s), T::one() - amp * ds / len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn h_middle_points() {
        for d in [0.2, 0.35, 0.5, 0.64, 0.9] {
            let (h, _) = phase_transform(PI * d, d);
            assert!((h - PI / 2.0).abs() < 1e-12);
            let (h, _) = phase_transform(PI * (1.0 + d), d);
            assert!((h - 1.5 * PI).abs() < 1e-12);
            let (h, dh) = phase_transform(TAU * d, d);
            assert!((h - PI).abs() < 1e-12 && (dh - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn h_is_identity_at_half() {
        for k in 0..50 {
            let phi = TAU * k as f64 / 50.0;
            let (h, dh) = phase_transform(phi, 0.5);
            assert!((h - phi).abs() < 1e-12 && (dh - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn f32_matches_f64() {
        for k in 0..40 {
            let phi = TAU * k as f64 / 40.0;
            let (h64, d64) = phase_transform(phi, 0.3);
            let (h32, d32) = phase_transform(phi as f32, 0.3f32);
            assert!((h64 - h32 as f64).abs() < 1e-5 && (d64 - d32 as f64).abs() < 1e-4);
            let (g64, _) = g2(0.9, 0.2, phi);
            let (g32, _) = g2(0.9f32, 0.2, phi as f32);
            assert!((g64 - g32 as f64).abs() < 1e-5);
        }
    }
}
