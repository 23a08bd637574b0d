//! Random states for tests and `simulate --random-init`.

use nalgebra::{UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::integrate::State;
use crate::model::{JointKind, Model};

/// A reproducible random state: each 1-DOF joint uniform within its limits (±1 rad or ±0.1 m
/// when unlimited), a free root at a random orientation within 1 m of the origin, joint velocities
/// uniform in ±1 rad/s (±0.1 m/s), base velocities uniform in ±1 rad/s and ±2 m/s. Prescribed
/// joints get random values too; simulators overwrite them with their motion.
pub fn random_state(model: &Model, seed: u64) -> State {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut q = model.neutral_q();
    let mut v = vec![0.0; model.nv];
    for b in &model.bodies {
        let j = &b.joint;
        let (qi, vi) = (j.q_index, j.v_index);
        match &j.kind {
            JointKind::Free => {
                for k in 0..3 {
                    q[qi + k] = rng.random_range(-1.0..1.0);
                }
                let axis = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let quat =
                    UnitQuaternion::from_scaled_axis(axis * std::f64::consts::PI / 3f64.sqrt());
                q[qi + 3] = quat.w;
                q[qi + 4] = quat.i;
                q[qi + 5] = quat.j;
                q[qi + 6] = quat.k;
                for k in 0..3 {
                    v[vi + k] = rng.random_range(-1.0..1.0);
                    v[vi + 3 + k] = rng.random_range(-2.0..2.0);
                }
            }
            JointKind::Planar { .. } => {
                for k in 0..2 {
                    q[qi + k] = rng.random_range(-1.0..1.0);
                    v[vi + k] = rng.random_range(-2.0..2.0);
                }
            }
            JointKind::Revolute { .. } | JointKind::Prismatic { .. } => {
                let scale = if matches!(j.kind, JointKind::Revolute { .. }) {
                    1.0
                } else {
                    0.1
                };
                let (lo, hi) = j.limit.unwrap_or((-scale, scale));
                q[qi] = if hi > lo {
                    rng.random_range(lo..hi)
                } else {
                    lo
                };
                v[vi] = rng.random_range(-scale..scale);
            }
            JointKind::Fixed => {}
        }
    }
    State { t: 0.0, q, v }
}
