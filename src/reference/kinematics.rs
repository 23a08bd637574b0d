//! Stage `kinematics`: joint transforms, body velocities and world poses from (q, v).

use nalgebra::{Matrix3, Vector3};

use super::Real;
use super::mechanism::Mechanism;
use super::spatial::{MotionVec, Xform};

/// Kinematic quantities of every body at one (q, v), filled by [`kinematics`].
#[derive(Clone, Debug)]
pub struct Kinematics<T: Real> {
    /// Plücker transform parent → body (the root's parent is the world).
    pub xform: Vec<Xform<T>>,
    /// Spatial velocity (ω, v) of each body, body coordinates.
    pub vel: Vec<MotionVec<T>>,
    /// Joint velocity S·q̇ of each body, body coordinates.
    pub joint_vel: Vec<MotionVec<T>>,
    /// Orientation of each body in the world (body-frame vectors → world-frame vectors).
    pub world_rot: Vec<Matrix3<T>>,
    /// Position of each body origin in the world, m.
    pub world_pos: Vec<Vector3<T>>,
}

impl<T: Real> Kinematics<T> {
    pub fn new(n: usize) -> Self {
        Self {
            xform: vec![Xform::identity(); n],
            vel: vec![MotionVec::zero(); n],
            joint_vel: vec![MotionVec::zero(); n],
            world_rot: vec![Matrix3::identity(); n],
            world_pos: vec![Vector3::zeros(); n],
        }
    }

    /// World-frame velocity of a body-fixed point given in body coordinates, m/s.
    pub fn point_velocity_world(&self, body: usize, point: &Vector3<T>) -> Vector3<T> {
        let v = &self.vel[body];
        self.world_rot[body] * (v.lin + v.ang.cross(point))
    }

    /// World position of a body-fixed point given in body coordinates, m.
    pub fn point_world(&self, body: usize, point: &Vector3<T>) -> Vector3<T> {
        self.world_pos[body] + self.world_rot[body] * point
    }
}

/// (q, v) → for every body: X_i, v_i = X_i v_parent + S_i q̇_i, world orientation and position.
/// Bodies are visited parents first (topological order of the model).
pub fn kinematics<T: Real>(mech: &Mechanism<T>, kin: &mut Kinematics<T>, q: &[T], v: &[T]) {
    for (i, b) in mech.bodies.iter().enumerate() {
        let x = b.xform(q);
        let vj = b.joint_velocity(v);
        let (v_parent, rot_p, pos_p) = match b.parent {
            Some(p) => (kin.vel[p], kin.world_rot[p], kin.world_pos[p]),
            None => (MotionVec::zero(), Matrix3::identity(), Vector3::zeros()),
        };
        kin.vel[i] = x.apply_motion(&v_parent) + vj;
        kin.joint_vel[i] = vj;
        kin.world_rot[i] = rot_p * x.rot.transpose();
        kin.world_pos[i] = pos_p + rot_p * x.pos;
        kin.xform[i] = x;
    }
}
