//! Desired trunk orientation at the end of a wingbeat (Wu & Popović 2003, appendix B) and the
//! rotation angle γ between orientations.
//!
//! The bird is assumed to accelerate along its own up axis (body +z), so the desired up axis is
//! the desired acceleration
//!
//!   a = a_c + a_t − g,   a_c = |q̇_p(t1)|² κ(s1) n(s1),
//!   a_t = −R(|q̇_p(t0)| − |q̇_p(t1)|) / Δt · v̂(s1),
//!
//! with κ, n the curvature and principal normal of the path at s1, R the ramp, v̂ the unit desired
//! velocity. Forward tangential acceleration is ignored (R). The extracted paper text gives a_t
//! as R(|q̇_p(t0)| − |q̇_p(t1)|)·v(s1)/|v(s1)| with its sign and units unclear: here it is a
//! deceleration (against the motion, so that a slowing bird is asked to pitch back) and divided
//! by Δt to be an acceleration.
//!
//! Facing: the horizontal part of the body forward axis (+x) is along the horizontal part of the
//! desired air velocity. Body frame: x forward, y left, z up; "horizontal" is perpendicular to
//! gravity. Near-vertical desired velocity (horizontal part below 5% of its magnitude, where the
//! paper says the rule is ill defined): the horizontal part of `fallback_forward` (e.g. the
//! trunk's current forward axis) is used instead, and world x if that is vertical too.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::path::Path;

/// Fraction of the desired air speed below which its horizontal part is not used for facing.
pub const VERTICAL_FRACTION: f64 = 0.05;

/// γ(a, b): absolute rotation angle (rad, in [0, π]) of the rotation taking orientation a to b.
pub fn rotation_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a.inverse() * b;
    let q = d.quaternion();
    2.0 * q.imag().norm().atan2(q.w.abs())
}

/// Desired acceleration a = a_c + a_t − g (m/s², world) at path point s1, from the trunk speeds
/// at the start (`speed_t0`) and end (`speed_t1`) of a wingbeat of duration `dt` (s).
pub fn desired_acceleration(
    path: &Path,
    s1: f64,
    speed_t0: f64,
    speed_t1: f64,
    dt: f64,
    gravity: &Vector3<f64>,
) -> Vector3<f64> {
    let (kappa, n) = path.curvature(s1);
    let a_c = n * (speed_t1 * speed_t1 * kappa);
    let decel = (speed_t0 - speed_t1).max(0.0) / dt.max(1e-12);
    let a_t = -path.tangent(s1) * decel;
    a_c + a_t - gravity
}

/// Desired orientation (body → world) with body +z along `accel` and the horizontal part of body
/// +x along the horizontal part of `air_velocity` (see the module docs for the fallbacks).
pub fn desired_orientation(
    accel: &Vector3<f64>,
    air_velocity: &Vector3<f64>,
    fallback_forward: &Vector3<f64>,
    gravity: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let up_world = if gravity.norm() > 0.0 {
        -gravity.normalize()
    } else {
        Vector3::z()
    };
    let horizontal = |v: &Vector3<f64>| v - up_world * v.dot(&up_world);
    let z = if accel.norm() > 1e-9 {
        accel.normalize()
    } else {
        up_world
    };
    let mut h = horizontal(air_velocity);
    if h.norm() <= VERTICAL_FRACTION * air_velocity.norm() || h.norm() < 1e-12 {
        h = horizontal(fallback_forward);
        if h.norm() < 1e-9 {
            h = horizontal(&Vector3::x());
            if h.norm() < 1e-9 {
                h = horizontal(&Vector3::y());
            }
        }
    }
    let h = h.normalize();
    // x in the vertical plane through h (normal side = up × h) and ⊥ z
    let side = up_world.cross(&h);
    let mut x = side.cross(&z);
    if x.norm() < 1e-9 {
        // up axis along the plane normal (a 90° bank): any forward ⊥ z in the plane will do
        x = h - z * h.dot(&z);
    }
    x = x.normalize();
    if x.dot(&h) < 0.0 {
        x = -x;
    }
    let y = z.cross(&x);
    let m = Matrix3::from_columns(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Desired orientation q̂_r(s1) of the trunk at the end of a wingbeat on `path` (the desired air
/// velocity is v(s1) − wind).
pub fn desired_orientation_on_path(
    path: &Path,
    s1: f64,
    speed_t0: f64,
    speed_t1: f64,
    dt: f64,
    gravity: &Vector3<f64>,
    wind: &Vector3<f64>,
    fallback_forward: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let a = desired_acceleration(path, s1, speed_t0, speed_t1, dt, gravity);
    desired_orientation(&a, &(path.velocity(s1) - wind), fallback_forward, gravity)
}
