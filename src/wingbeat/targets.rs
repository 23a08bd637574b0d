//! Desired joint values q̂(t) and rates q̂̇(t) of the 15 actuated DOFs of a Wu & Popović bird for
//! one wingbeat, blended with the previous one (§4.1–4.3).
//!
//! Time → phase. A wingbeat starts and ends at mid-upstroke (§4.3). With g1-phase φ (φ = 0 start
//! of the downstroke), t_0 the wingbeat's start, T its duration and d1 its g1 downstroke fraction,
//!
//!   φ(t) = π(1 + d1) + 2π(t − t_0)/T   (mod 2π),
//!
//! since h(π(1 + d1); d1) = 3π/2 is the middle of the upstroke. The g1-driven DOFs use
//! ψ1 = h(φ; d1). The g2-driven DOFs use ψ2 = h(φ − π(d1 − d2); d2): their own mid-downstroke
//! (φ = πd2) and mid-upstroke (φ = π(1 + d2)) then fall at the g1 ones (πd1 and π(1 + d1)), both
//! conditions giving the same offset π(d1 − d2). Both families therefore start each wingbeat at
//! their own mid-upstroke.
//!
//! Roles → joints (joint names of the Wu & Popović presets; `_l_` and `_r_` for the two wings):
//! | role | joint | function | parameters |
//! | --- | --- | --- | --- |
//! | dihedral | `shoulder_*_dihedral` | g1 | dihedral ↑↓ |
//! | sweep | `shoulder_*_sweep` | g2 | sweep ↑↓ |
//! | arm twist | `shoulder_*_twist` | g2, range shrunk by the fold | arm twist ↑↓, spread ↑↓ |
//! | elbow | `elbow_*_bend` | g2 | spread ↑↓ |
//! | forearm twist | `forearm_*_twist` | g2 | forearm twist ↑↓ |
//! | wrist | `wrist_*_bend` | g2 | spread ↑↓ |
//! | tail bend | `tail_bend` | g1 | tail bend ↑↓ |
//! | tail twist | `tail_twist` | constant | tail twist |
//! | tail spread | `tail_spread` | constant | tail spread |
//!
//! Normalised target n ∈ [0, 1] → q̂ = q^lo + (q^hi − q^lo)·n (joint limits). The spread value
//! g_sp (1 = fully spread) drives elbow and wrist: n = g_sp, or 1 − g_sp where the config says the
//! extended wing is at the lower limit. Arm twist (the hand is depressed as the wing folds,
//! §4.1): with fold f = 1 − g_sp, k = 1 − `arm_twist_fold_keep` and c = `arm_twist_fold_toward`,
//! the arm-twist range shrinks linearly toward c, [lo, hi] → [lo + fk(c − lo), hi − fk(hi − c)]
//! in normalised units, i.e. n = g_at + f·k·(c − g_at).

use super::blend::{blend, blend_weight};
use super::config::{Bound, ConfigError, WingbeatConfig};
use super::params::{
    DOWNSTROKE_1, DOWNSTROKE_2, DURATION, ParamsError, Stroke, TAIL_BEND_DOWN, TAIL_BEND_UP,
    TAIL_SPREAD, TAIL_TWIST, WingDof, WingbeatParams, wing_index,
};
use super::shape::{g1, g2, phase_transform, wrap_phase};
use crate::model::{Actuation, JointKind, Model};
use crate::reference::Real;
use crate::reference::mechanism::real;

/// Number of actuated DOFs driven by the wingbeat.
pub const N_ROLES: usize = 15;
/// Roles per wing, in order dihedral, sweep, arm twist, elbow, forearm twist, wrist.
pub const N_WING_ROLES: usize = 6;

/// Role indices (into [`ROLE_JOINTS`] and every per-role array); right wing = left + 6.
pub const ROLE_DIHEDRAL: usize = 0;
pub const ROLE_SWEEP: usize = 1;
pub const ROLE_ARM_TWIST: usize = 2;
pub const ROLE_ELBOW: usize = 3;
pub const ROLE_FOREARM_TWIST: usize = 4;
pub const ROLE_WRIST: usize = 5;
pub const ROLE_TAIL_BEND: usize = 12;
pub const ROLE_TAIL_TWIST: usize = 13;
pub const ROLE_TAIL_SPREAD: usize = 14;
/// The two forearm-twist roles (left, right): the set V of E_u.
pub const ROLE_FOREARM_TWISTS: [usize; 2] = [ROLE_FOREARM_TWIST, N_WING_ROLES + ROLE_FOREARM_TWIST];

/// Joint name of each role.
pub const ROLE_JOINTS: [&str; N_ROLES] = [
    "shoulder_l_dihedral",
    "shoulder_l_sweep",
    "shoulder_l_twist",
    "elbow_l_bend",
    "forearm_l_twist",
    "wrist_l_bend",
    "shoulder_r_dihedral",
    "shoulder_r_sweep",
    "shoulder_r_twist",
    "elbow_r_bend",
    "forearm_r_twist",
    "wrist_r_bend",
    "tail_bend",
    "tail_twist",
    "tail_spread",
];

/// A model that cannot be driven by wingbeats, or unusable parameters.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TargetsError {
    #[error("model `{model}` has no joint `{joint}` (needed by the wingbeat controller)")]
    MissingJoint { model: String, joint: &'static str },
    #[error("joint `{joint}` of model `{model}` must be a 1-DOF revolute or prismatic joint")]
    NotOneDof { model: String, joint: &'static str },
    #[error(
        "joint `{joint}` of model `{model}` needs a position limit (lo < hi) for wingbeat targets"
    )]
    NoLimit { model: String, joint: &'static str },
    #[error("joint `{joint}` of model `{model}` must have PD actuation to follow wingbeat targets")]
    NotPd { model: String, joint: &'static str },
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// One actuated joint of a role, with its limits and PD constants from the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatedJoint<T: Real> {
    /// Index in q.
    pub q_index: usize,
    /// Index in v (and τ).
    pub v_index: usize,
    /// Lower and upper position limit (rad or m).
    pub lo: T,
    pub hi: T,
    /// PD gains k_s (N·m/rad) and k_d (N·m·s/rad).
    pub kp: T,
    pub kd: T,
    /// |τ| bound, N·m; +∞ when the model gives none.
    pub torque_limit: T,
}

/// Finds the 15 role joints in a model by name and checks that each is a limited, PD-actuated
/// 1-DOF joint.
pub fn role_joints<T: Real>(model: &Model) -> Result<[ActuatedJoint<T>; N_ROLES], TargetsError> {
    let mut out = [ActuatedJoint {
        q_index: 0,
        v_index: 0,
        lo: T::zero(),
        hi: T::zero(),
        kp: T::zero(),
        kd: T::zero(),
        torque_limit: T::zero(),
    }; N_ROLES];
    for (r, &name) in ROLE_JOINTS.iter().enumerate() {
        let m = || model.name.clone();
        let joint = model
            .bodies
            .iter()
            .map(|b| &b.joint)
            .find(|j| j.name == name)
            .ok_or_else(|| TargetsError::MissingJoint {
                model: m(),
                joint: name,
            })?;
        if !matches!(
            joint.kind,
            JointKind::Revolute { .. } | JointKind::Prismatic { .. }
        ) {
            return Err(TargetsError::NotOneDof {
                model: m(),
                joint: name,
            });
        }
        let (lo, hi) = match joint.limit {
            Some((lo, hi)) if lo < hi && lo.is_finite() && hi.is_finite() => (lo, hi),
            _ => {
                return Err(TargetsError::NoLimit {
                    model: m(),
                    joint: name,
                });
            }
        };
        if joint.actuation != Actuation::Pd {
            return Err(TargetsError::NotPd {
                model: m(),
                joint: name,
            });
        }
        out[r] = ActuatedJoint {
            q_index: joint.q_index,
            v_index: joint.v_index,
            lo: real(lo),
            hi: real(hi),
            kp: real(joint.kp),
            kd: real(joint.kd),
            torque_limit: real(joint.torque_limit.unwrap_or(f64::INFINITY)),
        };
    }
    Ok(out)
}

/// One wingbeat's decoded parameters in the scalar type: timing and per-role (u^u, u^d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beat<T: Real> {
    /// Duration T, s.
    pub duration: T,
    /// Downstroke fractions d1 (g1 DOFs) and d2 (g2 DOFs).
    pub d1: T,
    pub d2: T,
    /// Per role: upstroke and downstroke values (equal for the constant tail DOFs); elbow and
    /// wrist hold the spread values.
    pub u_up: [T; N_ROLES],
    pub u_down: [T; N_ROLES],
    /// 1 − arm_twist_fold_keep and arm_twist_fold_toward.
    fold_k: T,
    fold_toward: T,
    /// Whether the extended wing is at the lower limit, for elbow and wrist.
    elbow_flip: bool,
    wrist_flip: bool,
}

impl<T: Real> Beat<T> {
    /// Decodes validated parameters with a bird's config.
    pub fn new(p: &WingbeatParams, c: &WingbeatConfig) -> Self {
        let mut u_up = [T::zero(); N_ROLES];
        let mut u_down = [T::zero(); N_ROLES];
        for side in [super::params::Side::Left, super::params::Side::Right] {
            let o = N_WING_ROLES * side as usize;
            let mut set = |role: usize, dof: WingDof| {
                u_up[o + role] = real(p[wing_index(side, dof, Stroke::Up)]);
                u_down[o + role] = real(p[wing_index(side, dof, Stroke::Down)]);
            };
            set(ROLE_DIHEDRAL, WingDof::Dihedral);
            set(ROLE_SWEEP, WingDof::Sweep);
            set(ROLE_ARM_TWIST, WingDof::ArmTwist);
            set(ROLE_ELBOW, WingDof::Spread);
            set(ROLE_FOREARM_TWIST, WingDof::ForearmTwist);
            set(ROLE_WRIST, WingDof::Spread);
        }
        u_up[ROLE_TAIL_BEND] = real(p[TAIL_BEND_UP]);
        u_down[ROLE_TAIL_BEND] = real(p[TAIL_BEND_DOWN]);
        u_up[ROLE_TAIL_TWIST] = real(p[TAIL_TWIST]);
        u_down[ROLE_TAIL_TWIST] = real(p[TAIL_TWIST]);
        u_up[ROLE_TAIL_SPREAD] = real(p[TAIL_SPREAD]);
        u_down[ROLE_TAIL_SPREAD] = real(p[TAIL_SPREAD]);
        Self {
            duration: real(c.duration(p[DURATION])),
            d1: real(c.downstroke_fraction(p[DOWNSTROKE_1])),
            d2: real(c.downstroke_fraction(p[DOWNSTROKE_2])),
            u_up,
            u_down,
            fold_k: real(1.0 - c.arm_twist_fold_keep),
            fold_toward: real(c.arm_twist_fold_toward),
            elbow_flip: c.elbow_extended == Bound::Lower,
            wrist_flip: c.wrist_extended == Bound::Lower,
        }
    }

    /// g1 phase φ ∈ [0, 2π) at time `tau` (s) after the wingbeat's start (any sign: cyclic).
    #[inline]
    pub fn phase(&self, tau: T) -> T {
        wrap_phase(T::pi() * (T::one() + self.d1) + T::two_pi() * tau / self.duration)
    }

    /// Whether `tau` s after the start lies in the upstroke of the g1 DOFs (h(φ; d1) ≥ π, i.e.
    /// φ ≥ 2πd1).
    #[inline]
    pub fn is_upstroke(&self, tau: T) -> bool {
        self.phase(tau) >= T::two_pi() * self.d1
    }

    /// Normalised targets n_r ∈ [0, 1] and their rates ṅ_r (1/s) of every role at `tau` s after
    /// the wingbeat's start, the curves extended cyclically.
    #[inline]
    pub fn eval(&self, tau: T) -> ([T; N_ROLES], [T; N_ROLES]) {
        let pi = T::pi();
        let omega = T::two_pi() / self.duration; // dφ/dt
        let phi = self.phase(tau);
        let (psi1, dh1) = phase_transform(phi, self.d1);
        let (psi2, dh2) = phase_transform(wrap_phase(phi - pi * (self.d1 - self.d2)), self.d2);
        let (dpsi1, dpsi2) = (dh1 * omega, dh2 * omega);
        let mut n = [T::zero(); N_ROLES];
        let mut nd = [T::zero(); N_ROLES];
        let (uu, ud) = (&self.u_up, &self.u_down);
        for side in 0..2 {
            let o = N_WING_ROLES * side;
            let mut set = |r: usize, (g, dg): (T, T), dpsi: T| {
                n[o + r] = g;
                nd[o + r] = dg * dpsi;
            };
            set(ROLE_DIHEDRAL, g1(uu[o], ud[o], psi1), dpsi1);
            let r = o + ROLE_SWEEP;
            set(ROLE_SWEEP, g2(uu[r], ud[r], psi2), dpsi2);
            let r = o + ROLE_FOREARM_TWIST;
            set(ROLE_FOREARM_TWIST, g2(uu[r], ud[r], psi2), dpsi2);
            // spread (1 = fully spread) drives elbow and wrist
            let r = o + ROLE_ELBOW;
            let (sp, dsp) = g2(uu[r], ud[r], psi2);
            let dsp = dsp * dpsi2;
            let flip = |f: bool| if f { (T::one() - sp, -dsp) } else { (sp, dsp) };
            (n[o + ROLE_ELBOW], nd[o + ROLE_ELBOW]) = flip(self.elbow_flip);
            (n[o + ROLE_WRIST], nd[o + ROLE_WRIST]) = flip(self.wrist_flip);
            // arm twist pulled toward `fold_toward` by k·fold: n = g + f k (c − g), f = 1 − sp
            let r = o + ROLE_ARM_TWIST;
            let (g, dg) = g2(uu[r], ud[r], psi2);
            let dg = dg * dpsi2;
            let fk = (T::one() - sp) * self.fold_k;
            let dfk = -dsp * self.fold_k;
            n[r] = g + fk * (self.fold_toward - g);
            nd[r] = dg * (T::one() - fk) + dfk * (self.fold_toward - g);
        }
        let r = ROLE_TAIL_BEND;
        let (g, dg) = g1(uu[r], ud[r], psi1);
        n[r] = g;
        nd[r] = dg * dpsi1;
        for r in [ROLE_TAIL_TWIST, ROLE_TAIL_SPREAD] {
            n[r] = uu[r];
            nd[r] = T::zero();
        }
        (n, nd)
    }
}

/// The PD targets of one wingbeat (the current one) blended with the previous one.
///
/// Times are absolute simulation times (s). The current wingbeat runs over
/// [t_start, t_start + T]; with a previous wingbeat, its targets are blended in over
/// [t_start − t_b, t_start + t_b], and the simulation of the current wingbeat should start at
/// [`WingbeatTargets::sim_start`] = t_start − t_b (§4.3: the previous wingbeat's end changes).
/// Without one, the current wingbeat's curves are used alone at every time (extended
/// cyclically). Evaluation does not allocate.
#[derive(Clone, Debug)]
pub struct WingbeatTargets<T: Real> {
    /// The role joints (indices, limits, gains) of the model.
    pub joints: [ActuatedJoint<T>; N_ROLES],
    prev: Beat<T>,
    cur: Beat<T>,
    has_prev: bool,
    t_start: T,
    t_b: T,
    config: WingbeatConfig,
}

impl<T: Real> WingbeatTargets<T> {
    /// Binds the model's role joints and decodes (previous, current) parameters; the current
    /// wingbeat starts at `t_start` (s), which is also the transition time t_i.
    pub fn new(
        model: &Model,
        config: &WingbeatConfig,
        prev: Option<&WingbeatParams>,
        cur: &WingbeatParams,
        t_start: f64,
    ) -> Result<Self, TargetsError> {
        config.validate()?;
        let joints = role_joints(model)?;
        let beat = Beat::new(&WingbeatParams::neutral(), config);
        let mut s = Self {
            joints,
            prev: beat,
            cur: beat,
            has_prev: false,
            t_start: real(t_start),
            t_b: T::zero(),
            config: config.clone(),
        };
        s.set_params(prev, cur, t_start)?;
        Ok(s)
    }

    /// Replaces the (previous, current) parameters and the start time, keeping the joints.
    pub fn set_params(
        &mut self,
        prev: Option<&WingbeatParams>,
        cur: &WingbeatParams,
        t_start: f64,
    ) -> Result<(), TargetsError> {
        cur.validate()?;
        let c = &self.config;
        self.cur = Beat::new(cur, c);
        let t_cur = c.duration(cur[DURATION]);
        let t_b = match prev {
            Some(p) => {
                p.validate()?;
                self.prev = Beat::new(p, c);
                c.blend_fraction * t_cur.min(c.duration(p[DURATION]))
            }
            None => {
                self.prev = self.cur;
                0.0
            }
        };
        self.has_prev = prev.is_some();
        self.t_b = real(t_b);
        self.t_start = real(t_start);
        Ok(())
    }

    /// The bird's wingbeat config.
    pub fn config(&self) -> &WingbeatConfig {
        &self.config
    }

    /// The current wingbeat's decoded parameters.
    pub fn current(&self) -> &Beat<T> {
        &self.cur
    }

    /// Start of the current wingbeat t_i, s.
    pub fn t_start(&self) -> T {
        self.t_start
    }

    /// End of the current wingbeat t_i + T, s.
    pub fn t_end(&self) -> T {
        self.t_start + self.cur.duration
    }

    /// Blend half-width t_b, s (0 without a previous wingbeat).
    pub fn blend_half_width(&self) -> T {
        self.t_b
    }

    /// Where a simulation of the current wingbeat starts: t_i − t_b.
    pub fn sim_start(&self) -> T {
        self.t_start - self.t_b
    }

    /// Whether time t lies in an upstroke (of the previous wingbeat before t_i, of the current one
    /// from t_i on); the u(t) of E_u.
    pub fn is_upstroke(&self, t: T) -> bool {
        let tau = t - self.t_start;
        if self.has_prev && tau < T::zero() {
            self.prev.is_upstroke(tau)
        } else {
            self.cur.is_upstroke(tau)
        }
    }

    /// Blended normalised targets and rates of every role at time t (s).
    #[inline]
    pub fn eval_normalized(&self, t: T) -> ([T; N_ROLES], [T; N_ROLES]) {
        let tau = t - self.t_start;
        let (nb, ndb) = self.cur.eval(tau);
        if !self.has_prev {
            return (nb, ndb);
        }
        let w = blend_weight(t, self.t_start, self.t_b);
        let (na, nda) = self.prev.eval(tau);
        let mut n = [T::zero(); N_ROLES];
        let mut nd = [T::zero(); N_ROLES];
        for r in 0..N_ROLES {
            (n[r], nd[r]) = blend(w, (na[r], nda[r]), (nb[r], ndb[r]));
        }
        (n, nd)
    }

    /// Desired joint values q̂ (rad or m) and rates q̂̇ (rad/s or m/s) of every role at time t.
    #[inline]
    pub fn eval(&self, t: T, q_hat: &mut [T; N_ROLES], qd_hat: &mut [T; N_ROLES]) {
        let (n, nd) = self.eval_normalized(t);
        for r in 0..N_ROLES {
            let j = &self.joints[r];
            let span = j.hi - j.lo;
            q_hat[r] = j.lo + span * n[r];
            qd_hat[r] = span * nd[r];
        }
    }
}
