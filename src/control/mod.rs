//! Stage `control`: PD actuation of the wingbeat targets (Wu & Popović 2003, §3):
//! τ_i = k_s,i (q̂_i − q_i) + k_d,i (q̂̇_i − q̇_i), clamped to |τ_i| ≤ torque_limit_i.
//!
//! Dataflow per derivative evaluation: `(t, q, v) → WingbeatTargets → (q̂, q̂̇) → PD → τ += …`.
//!
//! Composition: every [`Forces`] implementation receives `tau` and `fext` zeroed by the simulator
//! and must ADD into them. [`WingbeatController`] adds joint torques and leaves `fext` alone;
//! aerodynamics adds body forces; [`ComposedForces`] (or the pair [`Both`]) calls several in
//! order on the same buffers.

use crate::model::Model;
use crate::reference::{BodyForce, Forces, Kinematics, Mechanism, Real};
use crate::wingbeat::targets::ROLE_FOREARM_TWISTS;
use crate::wingbeat::{
    ActuatedJoint, N_ROLES, TargetsError, WingbeatConfig, WingbeatParams, WingbeatTargets,
};

/// PD torque k_p (q̂ − q) + k_d (q̂̇ − q̇), clamped to [−limit, limit] (limit = +∞ for none).
#[inline]
pub fn pd_torque<T: Real>(kp: T, kd: T, q_hat: T, qd_hat: T, q: T, qd: T, limit: T) -> T {
    (kp * (q_hat - q) + kd * (qd_hat - qd)).clamp(-limit, limit)
}

/// Drives the 15 wingbeat joints of a bird toward their blended targets.
#[derive(Clone, Debug)]
pub struct WingbeatController<T: Real> {
    pub targets: WingbeatTargets<T>,
    /// Torques of the last [`Forces::apply`] call, per role (N·m).
    pub last_tau: [T; N_ROLES],
}

impl<T: Real> WingbeatController<T> {
    /// Builds the targets for (previous, current) parameters with the current wingbeat starting at
    /// `t_start` (s); gains and torque limits come from the model's joints.
    pub fn new(
        model: &Model,
        config: &WingbeatConfig,
        prev: Option<&WingbeatParams>,
        cur: &WingbeatParams,
        t_start: f64,
    ) -> Result<Self, TargetsError> {
        Ok(Self::from_targets(WingbeatTargets::new(
            model, config, prev, cur, t_start,
        )?))
    }

    pub fn from_targets(targets: WingbeatTargets<T>) -> Self {
        Self {
            targets,
            last_tau: [T::zero(); N_ROLES],
        }
    }

    /// PD torque of every role at (t, q, v) (N·m), without touching any buffer.
    #[inline]
    pub fn torques(&self, t: T, q: &[T], v: &[T]) -> [T; N_ROLES] {
        let (mut q_hat, mut qd_hat) = ([T::zero(); N_ROLES], [T::zero(); N_ROLES]);
        self.targets.eval(t, &mut q_hat, &mut qd_hat);
        let mut tau = [T::zero(); N_ROLES];
        for r in 0..N_ROLES {
            let j: &ActuatedJoint<T> = &self.targets.joints[r];
            tau[r] = pd_torque(
                j.kp,
                j.kd,
                q_hat[r],
                qd_hat[r],
                q[j.q_index],
                v[j.v_index],
                j.torque_limit,
            );
        }
        tau
    }

    /// The forearm-twist torques (left, right) at (t, q, v), for E_u.
    #[inline]
    pub fn forearm_torques(&self, t: T, q: &[T], v: &[T]) -> [T; 2] {
        let tau = self.torques(t, q, v);
        [tau[ROLE_FOREARM_TWISTS[0]], tau[ROLE_FOREARM_TWISTS[1]]]
    }
}

impl<T: Real> Forces<T> for WingbeatController<T> {
    fn apply(
        &mut self,
        _: &Mechanism<T>,
        _: &Kinematics<T>,
        t: T,
        q: &[T],
        v: &[T],
        tau: &mut [T],
        _: &mut [BodyForce<T>],
    ) {
        self.last_tau = self.torques(t, q, v);
        for r in 0..N_ROLES {
            tau[self.targets.joints[r].v_index] += self.last_tau[r];
        }
    }
}

/// Several force models applied in order to the same (zeroed, then accumulated) buffers.
pub struct ComposedForces<'a, T: Real> {
    pub parts: Vec<&'a mut dyn Forces<T>>,
}

impl<'a, T: Real> ComposedForces<'a, T> {
    pub fn new(parts: Vec<&'a mut dyn Forces<T>>) -> Self {
        Self { parts }
    }
}

impl<T: Real> Forces<T> for ComposedForces<'_, T> {
    fn apply(
        &mut self,
        mech: &Mechanism<T>,
        kin: &Kinematics<T>,
        t: T,
        q: &[T],
        v: &[T],
        tau: &mut [T],
        fext: &mut [BodyForce<T>],
    ) {
        for p in self.parts.iter_mut() {
            p.apply(mech, kin, t, q, v, tau, fext);
        }
    }
}

/// Two force models applied in order (statically dispatched, no allocation).
pub struct Both<A, B>(pub A, pub B);

impl<T: Real, A: Forces<T>, B: Forces<T>> Forces<T> for Both<A, B> {
    fn apply(
        &mut self,
        mech: &Mechanism<T>,
        kin: &Kinematics<T>,
        t: T,
        q: &[T],
        v: &[T],
        tau: &mut [T],
        fext: &mut [BodyForce<T>],
    ) {
        self.0.apply(mech, kin, t, q, v, tau, fext);
        self.1.apply(mech, kin, t, q, v, tau, fext);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{Integrator, NoForces, Simulator, State};
    use crate::wingbeat::testbird::test_bird;

    #[test]
    fn pd_formula_and_clamp() {
        let inf = f64::INFINITY;
        // τ = kp (q̂ − q) + kd (q̂̇ − q̇)
        assert_eq!(
            pd_torque(10.0, 0.5, 1.0, 2.0, 0.25, -1.0, inf),
            10.0 * 0.75 + 0.5 * 3.0
        );
        assert_eq!(pd_torque(10.0, 0.5, 1.0, 2.0, 0.25, -1.0, 4.0), 4.0);
        assert_eq!(pd_torque(10.0, 0.5, -1.0, 0.0, 0.25, 0.0, 4.0), -4.0);
        assert_eq!(pd_torque(3.0f32, 0.0, 0.5, 0.0, 0.5, 0.0, 1.0), 0.0);
    }

    struct Push(f64);
    impl Forces<f64> for Push {
        fn apply(
            &mut self,
            _: &Mechanism<f64>,
            _: &Kinematics<f64>,
            _: f64,
            _: &[f64],
            _: &[f64],
            tau: &mut [f64],
            fext: &mut [BodyForce<f64>],
        ) {
            for t in tau.iter_mut() {
                *t += self.0;
            }
            fext[0].force.z += self.0;
        }
    }

    #[test]
    fn controller_adds_torques_and_composes() {
        let model = test_bird();
        let mech = Mechanism::<f64>::new(&model);
        let kin = Kinematics::new(model.bodies.len());
        let p = WingbeatParams::neutral();
        let mut c =
            WingbeatController::<f64>::new(&model, &WingbeatConfig::default(), None, &p, 0.0)
                .unwrap();
        let state = crate::reference::random_state(&model, 4);
        let expect = c.torques(0.05, &state.q, &state.v);
        // every role torque is the PD of its joint, clamped to the model's limit of 5 N·m
        let (mut qh, mut qdh) = ([0.0; N_ROLES], [0.0; N_ROLES]);
        c.targets.eval(0.05, &mut qh, &mut qdh);
        for r in 0..N_ROLES {
            let j = c.targets.joints[r];
            let raw = 2.0 * (qh[r] - state.q[j.q_index]) + 0.02 * (qdh[r] - state.v[j.v_index]);
            assert!((expect[r] - raw.clamp(-5.0, 5.0)).abs() < 1e-12);
        }
        let mut push = Push(1.0);
        let mut tau = vec![0.0; model.nv];
        let mut fext = vec![BodyForce::zero(); model.bodies.len()];
        {
            let mut all = ComposedForces::new(vec![&mut push, &mut c]);
            all.apply(&mech, &kin, 0.05, &state.q, &state.v, &mut tau, &mut fext);
        }
        for r in 0..N_ROLES {
            let vi = c.targets.joints[r].v_index;
            assert!(
                (tau[vi] - (1.0 + expect[r])).abs() < 1e-12,
                "controller must add"
            );
        }
        assert_eq!(
            &tau[0..6],
            &[1.0; 6],
            "the free root gets no controller torque"
        );
        assert_eq!(fext[0].force.z, 1.0, "fext untouched by the controller");
        assert_eq!(c.last_tau, expect);
        let f = c.forearm_torques(0.05, &state.q, &state.v);
        assert_eq!(f, [expect[4], expect[10]]);
    }

    #[test]
    fn pd_tracks_the_targets() {
        // no gravity: the controlled joints follow their targets better than the passive ones
        let mut model = test_bird();
        model.gravity = nalgebra::Vector3::zeros();
        for b in &mut model.bodies[1..] {
            (b.joint.kp, b.joint.kd, b.joint.torque_limit) = (50.0, 1.0, None);
        }
        let cfg = WingbeatConfig::default();
        let mut p = WingbeatParams::neutral();
        p.values
            .iter_mut()
            .enumerate()
            .for_each(|(i, x)| *x = (i % 5) as f64 / 4.0);
        let mut c = WingbeatController::<f64>::new(&model, &cfg, None, &p, 0.0).unwrap();
        let mut sim = Simulator::<f64>::new(&model, Integrator::Rk4, 2e-4);
        let mut a = State {
            t: 0.0,
            q: model.neutral_q(),
            v: vec![0.0; model.nv],
        };
        let mut b = a.clone();
        let err = |s: &State<f64>, c: &WingbeatController<f64>| {
            let (mut qh, mut qdh) = ([0.0; N_ROLES], [0.0; N_ROLES]);
            c.targets.eval(s.t, &mut qh, &mut qdh);
            (0..N_ROLES)
                .map(|r| (qh[r] - s.q[c.targets.joints[r].q_index]).abs())
                .sum::<f64>()
                / N_ROLES as f64
        };
        for _ in 0..1500 {
            sim.step_with(&mut a, &mut c);
            sim.step_with(&mut b, &mut NoForces);
        }
        assert!(a.is_finite());
        let (ea, eb) = (err(&a, &c), err(&b, &c));
        assert!(ea < 0.1 * eb, "PD tracking error {ea} vs uncontrolled {eb}");
    }
}
