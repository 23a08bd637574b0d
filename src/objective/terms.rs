//! The six objective terms of one wingbeat (Wu & Popović 2003, §5.1), their per-step accumulator
//! and the per-bird weights.
//!
//! With q_p the trunk's centre of mass, q_r its orientation, s1 the point of the (merging) path
//! closest to q_p(t1), q̂_r(s1) the desired orientation, γ the rotation angle and R(x) = max(x, 0):
//! - E_p = |q_p(t1) − p(s1)|²                                       (m²)
//! - E_v = |q̇_p(t1) − v(s1)|²                                       (m²/s²)
//! - E_q = γ²(q_r(t1), q̂_r(s1))                                     (rad²)
//! - E_ω = R(g_ω ∫|ω| dt + (1 − g_ω) max|ω| Δt − Δγ), Δγ = γ(q_r(t0), q̂_r(s1))   (rad)
//! - E_u = (1/m²) Σ_{j∈V} [g_u ∫ τ_j² u(t) dt + (1 − g_u) max_t τ_j² u(t)], V the two forearm
//!   twists, u(t) = 1 in the upstroke (units as in the paper: the two parts differ by a second)
//! - E_b = (1/|F|) Σ_{j∈F} ∫ b_j² dt, b_j ≥ 0 the speed at which feather j moves backward
//!   through the air                                                (m²/s)
//!
//! Integrals are accumulated once per simulation step as Σ f(t_k)·Δt (the value at the end of
//! each step), maxima over the same samples.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::orientation::{desired_orientation_on_path, rotation_angle};
use super::path::Path;
use crate::reference::Real;

/// Weights w of the objective and the mixing constants g_ω, g_u (paper's Table 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// w_p (default 1000, eagle and raven).
    pub p: f64,
    /// w_v (default 10).
    pub v: f64,
    /// w_q (default 300).
    pub q: f64,
    /// w_ω (default 2).
    pub omega: f64,
    /// w_u (default 1).
    pub u: f64,
    /// w_b (default 100).
    pub b: f64,
    /// g_ω: share of the integral in E_ω (default 0.5).
    pub g_omega: f64,
    /// g_u: share of the integral in E_u (default 0.1).
    pub g_u: f64,
    /// How E_v samples the trunk's velocity (default: the paper's, at t1).
    #[serde(skip_serializing_if = "SpeedSample::is_end")]
    pub v_sample: SpeedSample,
}

/// How E_v samples the trunk's velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedSample {
    /// The paper's: E_v = |q̇_p(t1) − v(s1)|², the velocity at the wingbeat's last instant.
    #[default]
    End,
    /// Over the wingbeat: E_v = |v̄ − v̄_des|² with v̄ = (q_p(t1) − q_p(t0)) / (t1 − t0), the
    /// trunk's mean velocity, and v̄_des = (p(s1) − p(s0)) / ∫_{s0}^{s1} ds / |v(s)|, the mean
    /// velocity of a bird that flies the path from s0 (closest to q_p(t0)) to s1 at its desired
    /// speed. Within a wingbeat the trunk's speed swings by 0.2–1.0 m/s (the eagle's quick
    /// cruise), and the end sample lets a wingbeat time that swing instead of keeping its speed
    /// (docs/validation.md section 5).
    Mean,
}

impl SpeedSample {
    fn is_end(&self) -> bool {
        *self == SpeedSample::End
    }
}

impl Default for Weights {
    /// The eagle's (and raven's) weights.
    fn default() -> Self {
        Self::eagle()
    }
}

impl Weights {
    /// Eagle: 1000, 10, 300, 2, 1, 100; g_ω = 0.5, g_u = 0.1.
    pub fn eagle() -> Self {
        Self {
            p: 1000.0,
            v: 10.0,
            q: 300.0,
            omega: 2.0,
            u: 1.0,
            b: 100.0,
            g_omega: 0.5,
            g_u: 0.1,
            v_sample: SpeedSample::End,
        }
    }

    /// Raven: same as the eagle.
    pub fn raven() -> Self {
        Self::eagle()
    }

    /// Sparrow: 10000, 100, 300, 2, 1, 100; g_ω = 0.5, g_u = 0.1.
    pub fn sparrow() -> Self {
        Self {
            p: 10000.0,
            v: 100.0,
            ..Self::eagle()
        }
    }
}

/// The six terms of one wingbeat, each unweighted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveTerms {
    pub p: f64,
    pub v: f64,
    pub q: f64,
    pub omega: f64,
    pub u: f64,
    pub b: f64,
}

impl ObjectiveTerms {
    /// Every term +∞: the terms of a diverged or invalid candidate.
    pub const INFINITE: Self = Self {
        p: f64::INFINITY,
        v: f64::INFINITY,
        q: f64::INFINITY,
        omega: f64::INFINITY,
        u: f64::INFINITY,
        b: f64::INFINITY,
    };

    /// E = w_p E_p + w_v E_v + w_q E_q + w_ω E_ω + w_u E_u + w_b E_b; +∞ if any term is not
    /// finite (a diverged candidate).
    pub fn weighted(&self, w: &Weights) -> f64 {
        let e = w.p * self.p
            + w.v * self.v
            + w.q * self.q
            + w.omega * self.omega
            + w.u * self.u
            + w.b * self.b;
        if e.is_finite() { e } else { f64::INFINITY }
    }

    /// The terms in the order p, v, q, ω, u, b.
    pub fn as_array(&self) -> [f64; 6] {
        [self.p, self.v, self.q, self.omega, self.u, self.b]
    }
}

/// Position, velocity and orientation of the trunk (world frame) at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrunkState {
    /// Centre of mass q_p, m.
    pub pos: Vector3<f64>,
    /// Velocity of the centre of mass q̇_p, m/s.
    pub vel: Vector3<f64>,
    /// Orientation q_r (body → world).
    pub rot: UnitQuaternion<f64>,
}

impl TrunkState {
    /// From a free root's coordinates q = [p, w, x, y, z], v = [ω_body, v_body] (the first 7 and
    /// 6 entries) and the trunk's centre of mass `com` in its body frame:
    /// q_p = p + R·com, q̇_p = R(v_body + ω_body × com).
    pub fn from_root<T: Real>(q: &[T], v: &[T], com: &Vector3<f64>) -> Self {
        let f = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN);
        let quat =
            UnitQuaternion::from_quaternion(Quaternion::new(f(q[3]), f(q[4]), f(q[5]), f(q[6])));
        let rot = quat.to_rotation_matrix();
        let p = Vector3::new(f(q[0]), f(q[1]), f(q[2]));
        let w = Vector3::new(f(v[0]), f(v[1]), f(v[2]));
        let vb = Vector3::new(f(v[3]), f(v[4]), f(v[5]));
        Self {
            pos: p + rot * com,
            vel: rot * (vb + w.cross(com)),
            rot: quat,
        }
    }
}

/// Running integrals and maxima of one wingbeat, updated once per simulation step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectiveAccumulator<T: Real> {
    /// ∫|ω| dt, rad.
    pub omega_integral: T,
    /// max |ω|, rad/s.
    pub omega_max: T,
    /// ∫ τ_j² u(t) dt per forearm twist (left, right), N²m²s.
    pub tau2_integral: [T; 2],
    /// max τ_j² u(t) per forearm twist, N²m².
    pub tau2_max: [T; 2],
    /// Σ_j ∫ b_j² dt over the feathers, m²/s.
    pub backward2_integral: T,
    /// Number of feathers |F| (the length of the last backward-speed slice).
    pub feathers: usize,
    /// Σ Δt, s.
    pub elapsed: T,
}

impl<T: Real> Default for ObjectiveAccumulator<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> ObjectiveAccumulator<T> {
    /// Casts the accumulated values to another scalar type.
    pub fn cast<U: Real>(&self) -> ObjectiveAccumulator<U> {
        let c = |x: T| -> U {
            crate::reference::mechanism::real(
                nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN),
            )
        };
        ObjectiveAccumulator {
            omega_integral: c(self.omega_integral),
            omega_max: c(self.omega_max),
            tau2_integral: self.tau2_integral.map(c),
            tau2_max: self.tau2_max.map(c),
            backward2_integral: c(self.backward2_integral),
            feathers: self.feathers,
            elapsed: c(self.elapsed),
        }
    }

    pub fn new() -> Self {
        Self {
            omega_integral: T::zero(),
            omega_max: T::zero(),
            tau2_integral: [T::zero(); 2],
            tau2_max: [T::zero(); 2],
            backward2_integral: T::zero(),
            feathers: 0,
            elapsed: T::zero(),
        }
    }

    /// One step of length `dt` (s) ending in a state with trunk angular velocity `omega` (rad/s,
    /// any frame), forearm-twist torques `forearm_tau` (N·m, left, right), upstroke flag u(t), and
    /// the backward speeds of the feathers (m/s; negative or zero when a feather moves forward).
    #[inline]
    pub fn update(
        &mut self,
        dt: T,
        omega: &Vector3<T>,
        forearm_tau: [T; 2],
        upstroke: bool,
        backward_speeds: &[T],
    ) {
        let w = omega.norm();
        self.omega_integral += w * dt;
        self.omega_max = self.omega_max.max(w);
        let u = if upstroke { T::one() } else { T::zero() };
        for j in 0..2 {
            let t2 = forearm_tau[j] * forearm_tau[j] * u;
            self.tau2_integral[j] += t2 * dt;
            self.tau2_max[j] = self.tau2_max[j].max(t2);
        }
        let mut b2 = T::zero();
        for &b in backward_speeds {
            let b = b.max(T::zero());
            b2 += b * b;
        }
        self.backward2_integral += b2 * dt;
        self.feathers = backward_speeds.len();
        self.elapsed += dt;
    }

    /// The terms at the end of the wingbeat.
    ///
    /// `start` and `end` are the trunk at t0 (where accumulation began, e.g. the backed-up
    /// t_i − t_b) and at t1 = t0 + `elapsed`; `ctx` gives the (merging) path the wingbeat is
    /// measured against, a hint near the expected s1, the mass, gravity, wind and g_ω, g_u. On
    /// near-vertical paths the desired facing falls back on the trunk's forward axis at t1.
    pub fn finalize(
        &self,
        ctx: &FinalizeContext<'_>,
        start: &TrunkState,
        end: &TrunkState,
    ) -> Evaluation {
        let f = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN);
        let path = ctx.path;
        let dt = f(self.elapsed);
        let s1 = path.closest_s(&end.pos, ctx.hint);
        let e_p = (end.pos - path.position(s1)).norm_squared();
        let e_v = match ctx.weights.v_sample {
            SpeedSample::End => (end.vel - path.velocity(s1)).norm_squared(),
            SpeedSample::Mean => {
                let mean = (end.pos - start.pos) / dt;
                (mean - mean_desired_velocity(path, path.closest_s(&start.pos, None), s1))
                    .norm_squared()
            }
        };
        let desired = desired_orientation_on_path(
            path,
            s1,
            start.vel.norm(),
            end.vel.norm(),
            dt,
            &ctx.gravity,
            &ctx.wind,
            &(end.rot * Vector3::x()),
        );
        let gamma = rotation_angle(&end.rot, &desired);
        let d_gamma = rotation_angle(&start.rot, &desired);
        let g_w = ctx.weights.g_omega;
        let e_w = (g_w * f(self.omega_integral) + (1.0 - g_w) * f(self.omega_max) * dt - d_gamma)
            .max(0.0);
        let g_u = ctx.weights.g_u;
        let e_u = (0..2)
            .map(|j| g_u * f(self.tau2_integral[j]) + (1.0 - g_u) * f(self.tau2_max[j]))
            .sum::<f64>()
            / (ctx.mass * ctx.mass);
        let e_b = if self.feathers > 0 {
            f(self.backward2_integral) / self.feathers as f64
        } else {
            0.0
        };
        Evaluation {
            terms: ObjectiveTerms {
                p: e_p,
                v: e_v,
                q: gamma * gamma,
                omega: e_w,
                u: e_u,
                b: e_b,
            },
            s1,
            desired,
        }
    }
}

/// v̄_des of [`SpeedSample::Mean`]: (p(s1) − p(s0)) / T with T = [`Path::travel_time`] from s0
/// to s1; v(s1) where the arc is too short to have a mean (s1 − s0 < 1 mm).
fn mean_desired_velocity(path: &Path, s0: f64, s1: f64) -> Vector3<f64> {
    if s1 - s0 < 1e-3 {
        return path.velocity(s1);
    }
    (path.position(s1) - path.position(s0)) / path.travel_time(s0, s1)
}

/// What [`ObjectiveAccumulator::finalize`] needs besides the accumulated values.
#[derive(Clone, Debug)]
pub struct FinalizeContext<'a> {
    /// The (merging) path p′, v′.
    pub path: &'a Path,
    /// Arclength near s1 for [`Path::closest_s`]; `None` searches the whole path.
    pub hint: Option<f64>,
    /// The bird's mass m, kg.
    pub mass: f64,
    /// Gravity, m/s², world.
    pub gravity: Vector3<f64>,
    /// Wind velocity, m/s, world (the desired air velocity is v(s1) − wind).
    pub wind: Vector3<f64>,
    /// Supplies g_ω and g_u.
    pub weights: &'a Weights,
}

/// The terms of one wingbeat with what they were measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    pub terms: ObjectiveTerms,
    /// s1: arclength of the path point closest to q_p(t1), m.
    pub s1: f64,
    /// q̂_r(s1).
    pub desired: UnitQuaternion<f64>,
}
