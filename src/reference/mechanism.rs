//! The model cast to the reference's scalar type, with per-body constants precomputed.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::Real;
use super::spatial::{MotionVec, RigidInertia, Xform};
use crate::model::{Actuation, JointKind, Model, Motion};

/// Joint type with axes in the scalar type (unit vectors in the joint frame).
#[derive(Clone, Copy, Debug)]
pub enum JointType<T: Real> {
    Free,
    Planar([Vector3<T>; 2]),
    Revolute(Vector3<T>),
    Prismatic(Vector3<T>),
    Fixed,
}

/// Per-body constants of the reference.
#[derive(Clone, Debug)]
pub struct BodyParams<T: Real> {
    pub parent: Option<usize>,
    /// Orientation of the joint frame in the parent frame (joint-frame → parent-frame vectors).
    pub origin_rot: Matrix3<T>,
    /// Position of the joint frame origin in the parent frame, m.
    pub origin_pos: Vector3<T>,
    pub joint: JointType<T>,
    pub q_index: usize,
    pub v_index: usize,
    pub nv: usize,
    /// Spatial inertia about the body origin, body coordinates.
    pub inertia: RigidInertia<T>,
    pub mass: T,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<T>,
    /// Viscous damping per DOF (N·m·s/rad or N·s/m).
    pub damping: T,
    /// Prescribed motion of a 1-DOF joint (evaluated in f64, then cast).
    pub motion: Option<Motion>,
}

/// A [`Model`] in scalar type `T`: what every reference algorithm reads.
#[derive(Clone, Debug)]
pub struct Mechanism<T: Real> {
    pub bodies: Vec<BodyParams<T>>,
    /// Gravitational acceleration in the world frame, m/s².
    pub gravity: Vector3<T>,
    pub nq: usize,
    pub nv: usize,
}

/// Casts an f64 to the scalar type.
#[inline]
pub fn real<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

fn vec3<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(real)
}

impl<T: Real> Mechanism<T> {
    /// Casts a compiled model to scalar type `T`.
    pub fn new(model: &Model) -> Self {
        let bodies = model
            .bodies
            .iter()
            .map(|b| {
                let joint = match &b.joint.kind {
                    JointKind::Free => JointType::Free,
                    JointKind::Planar { axes } => {
                        JointType::Planar([vec3(&axes[0]), vec3(&axes[1])])
                    }
                    JointKind::Revolute { axis } => JointType::Revolute(vec3(axis)),
                    JointKind::Prismatic { axis } => JointType::Prismatic(vec3(axis)),
                    JointKind::Fixed => JointType::Fixed,
                };
                let com = vec3(&b.com);
                let inertia_com = b.inertia.map(real);
                BodyParams {
                    parent: b.parent,
                    origin_rot: b.origin_rot.to_rotation_matrix().matrix().map(real),
                    origin_pos: vec3(&b.origin_pos),
                    joint,
                    q_index: b.joint.q_index,
                    v_index: b.joint.v_index,
                    nv: b.joint.kind.nv(),
                    inertia: RigidInertia::from_com(real(b.mass), com, inertia_com),
                    mass: real(b.mass),
                    com,
                    damping: real(b.joint.damping),
                    motion: match &b.joint.actuation {
                        Actuation::Prescribed(m) => Some(m.clone()),
                        _ => None,
                    },
                }
            })
            .collect();
        Self {
            bodies,
            gravity: vec3(&model.gravity),
            nq: model.nq,
            nv: model.nv,
        }
    }

    /// Whether any joint has a prescribed motion.
    pub fn has_prescribed(&self) -> bool {
        self.bodies.iter().any(|b| b.motion.is_some())
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> T {
        self.bodies.iter().fold(T::zero(), |s, b| s + b.mass)
    }
}

impl<T: Real> BodyParams<T> {
    /// The k-th column of the motion subspace S (body coordinates). S is constant in body
    /// coordinates for every joint type here, so the joint velocity-product term c_J is zero.
    #[inline]
    pub fn subspace(&self, k: usize) -> MotionVec<T> {
        let z = Vector3::zeros();
        match &self.joint {
            JointType::Revolute(a) => MotionVec::new(*a, z),
            JointType::Prismatic(a) => MotionVec::new(z, *a),
            JointType::Planar(axes) => MotionVec::new(z, axes[k]),
            JointType::Free => {
                let mut e = Vector3::zeros();
                e[k % 3] = T::one();
                if k < 3 {
                    MotionVec::new(e, z)
                } else {
                    MotionVec::new(z, e)
                }
            }
            JointType::Fixed => MotionVec::zero(),
        }
    }

    /// Joint velocity S·q̇ (body coordinates).
    #[inline]
    pub fn joint_velocity(&self, v: &[T]) -> MotionVec<T> {
        let i = self.v_index;
        match &self.joint {
            JointType::Revolute(a) => MotionVec::new(*a * v[i], Vector3::zeros()),
            JointType::Prismatic(a) => MotionVec::new(Vector3::zeros(), *a * v[i]),
            JointType::Planar(axes) => {
                MotionVec::new(Vector3::zeros(), axes[0] * v[i] + axes[1] * v[i + 1])
            }
            JointType::Free => MotionVec::new(
                Vector3::new(v[i], v[i + 1], v[i + 2]),
                Vector3::new(v[i + 3], v[i + 4], v[i + 5]),
            ),
            JointType::Fixed => MotionVec::zero(),
        }
    }

    /// Transform from the parent frame to this body's frame at configuration q:
    /// child pose in the parent = origin · joint(q).
    pub fn xform(&self, q: &[T]) -> Xform<T> {
        let i = self.q_index;
        let (rot, pos) = match &self.joint {
            JointType::Fixed => (self.origin_rot, self.origin_pos),
            JointType::Revolute(a) => {
                let r = axis_angle(a, q[i]);
                (self.origin_rot * r, self.origin_pos)
            }
            JointType::Prismatic(a) => (
                self.origin_rot,
                self.origin_pos + self.origin_rot * (*a * q[i]),
            ),
            JointType::Planar(axes) => (
                self.origin_rot,
                self.origin_pos + self.origin_rot * (axes[0] * q[i] + axes[1] * q[i + 1]),
            ),
            JointType::Free => {
                let r = quat_matrix(&q[i + 3..i + 7]);
                let p = Vector3::new(q[i], q[i + 1], q[i + 2]);
                (self.origin_rot * r, self.origin_pos + self.origin_rot * p)
            }
        };
        // rot: child → parent; the Plücker transform parent → child uses its transpose.
        Xform {
            rot: rot.transpose(),
            pos,
        }
    }
}

/// Rotation matrix of angle θ (rad) about the unit axis a (Rodrigues).
#[inline]
pub fn axis_angle<T: Real>(a: &Vector3<T>, theta: T) -> Matrix3<T> {
    let (s, c) = theta.sin_cos();
    let k = super::spatial::skew(a);
    Matrix3::identity() + k * s + k * k * (T::one() - c)
}

/// Rotation matrix of the quaternion [w, x, y, z] (normalized first).
#[inline]
pub fn quat_matrix<T: Real>(wxyz: &[T]) -> Matrix3<T> {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]));
    q.to_rotation_matrix().into_inner()
}
