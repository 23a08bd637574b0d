//! Spatial (6D) algebra after Featherstone, *Rigid Body Dynamics Algorithms* (2008), ch. 2.
//!
//! Ordering is angular first: a motion vector is (ω, v), a force vector is (n, f). Coordinates are
//! always those of some body frame; `v` is the velocity of the body-fixed point at that frame's
//! origin, `n` the moment about that origin.

use nalgebra::{Matrix3, Vector3};

use super::Real;

/// Spatial motion vector (velocity or acceleration): angular part (rad/s) and linear part (m/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionVec<T: Real> {
    pub ang: Vector3<T>,
    pub lin: Vector3<T>,
}

/// Spatial force vector: moment (N·m) about the frame origin and force (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceVec<T: Real> {
    pub ang: Vector3<T>,
    pub lin: Vector3<T>,
}

impl<T: Real> MotionVec<T> {
    pub fn zero() -> Self {
        Self {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }
    pub fn new(ang: Vector3<T>, lin: Vector3<T>) -> Self {
        Self { ang, lin }
    }
    /// Motion cross product v ×ₘ m = (ω × m_ω, ω × m_v + v × m_ω).
    pub fn cross_motion(&self, m: &MotionVec<T>) -> MotionVec<T> {
        MotionVec {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }
    /// Force cross product v ×* f = (ω × n + v × f, ω × f).
    pub fn cross_force(&self, f: &ForceVec<T>) -> ForceVec<T> {
        ForceVec {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }
    /// Power pairing m · f.
    pub fn dot(&self, f: &ForceVec<T>) -> T {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
    pub fn scale(&self, s: T) -> Self {
        Self {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
}

impl<T: Real> std::ops::Add for MotionVec<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl<T: Real> std::ops::AddAssign for MotionVec<T> {
    fn add_assign(&mut self, o: Self) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

impl<T: Real> ForceVec<T> {
    pub fn zero() -> Self {
        Self {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }
    pub fn new(ang: Vector3<T>, lin: Vector3<T>) -> Self {
        Self { ang, lin }
    }
    pub fn scale(&self, s: T) -> Self {
        Self {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
}

impl<T: Real> std::ops::Add for ForceVec<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl<T: Real> std::ops::Sub for ForceVec<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
}

impl<T: Real> std::ops::AddAssign for ForceVec<T> {
    fn add_assign(&mut self, o: Self) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

impl<T: Real> std::ops::SubAssign for ForceVec<T> {
    fn sub_assign(&mut self, o: Self) {
        self.ang -= o.ang;
        self.lin -= o.lin;
    }
}

/// Plücker coordinate transform from frame A to frame B: `X = rot(E) · xlt(r)`, where `r` is the
/// position of B's origin in A coordinates and `E` rotates A coordinates into B coordinates.
#[derive(Clone, Copy, Debug)]
pub struct Xform<T: Real> {
    pub rot: Matrix3<T>,
    pub pos: Vector3<T>,
}

impl<T: Real> Xform<T> {
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }
    /// X·m = (E ω, E (v − r × ω)).
    pub fn apply_motion(&self, m: &MotionVec<T>) -> MotionVec<T> {
        MotionVec {
            ang: self.rot * m.ang,
            lin: self.rot * (m.lin - self.pos.cross(&m.ang)),
        }
    }
    /// X⁻¹·m = (Eᵀ ω, Eᵀ v + r × Eᵀ ω): motion from B back to A coordinates.
    pub fn inv_apply_motion(&self, m: &MotionVec<T>) -> MotionVec<T> {
        let ang = self.rot.tr_mul(&m.ang);
        MotionVec {
            ang,
            lin: self.rot.tr_mul(&m.lin) + self.pos.cross(&ang),
        }
    }
    /// X*·f = (E (n − r × f), E f): force from A to B coordinates.
    pub fn apply_force(&self, f: &ForceVec<T>) -> ForceVec<T> {
        ForceVec {
            ang: self.rot * (f.ang - self.pos.cross(&f.lin)),
            lin: self.rot * f.lin,
        }
    }
    /// Xᵀ·f = (Eᵀ n + r × Eᵀ f, Eᵀ f): force from B back to A coordinates.
    pub fn inv_apply_force(&self, f: &ForceVec<T>) -> ForceVec<T> {
        let lin = self.rot.tr_mul(&f.lin);
        ForceVec {
            ang: self.rot.tr_mul(&f.ang) + self.pos.cross(&lin),
            lin,
        }
    }
    /// Composition `self · other` (first `other`: A→B, then `self`: B→C).
    pub fn compose(&self, other: &Xform<T>) -> Xform<T> {
        // r_AC = r_AB + E_ABᵀ r_BC, E_AC = E_BC E_AB
        Xform {
            rot: self.rot * other.rot,
            pos: other.pos + other.rot.tr_mul(&self.pos),
        }
    }
}

/// Skew-symmetric matrix [r]× with [r]× a = r × a.
pub fn skew<T: Real>(r: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -r.z, r.y, r.z, z, -r.x, -r.y, r.x, z)
}

/// Rigid-body spatial inertia about a frame origin, stored as (m, h = m c, I_o), with c the centre
/// of mass and I_o the rotational inertia about the frame origin.
#[derive(Clone, Copy, Debug)]
pub struct RigidInertia<T: Real> {
    pub mass: T,
    pub h: Vector3<T>,
    pub rot_inertia: Matrix3<T>,
}

impl<T: Real> RigidInertia<T> {
    /// From mass, centre of mass c and the inertia about the centre of mass:
    /// I_o = I_c + m ([c]×)ᵀ[c]× (parallel-axis theorem).
    pub fn from_com(mass: T, com: Vector3<T>, inertia_com: Matrix3<T>) -> Self {
        let cx = skew(&com);
        Self {
            mass,
            h: com * mass,
            rot_inertia: inertia_com + cx.transpose() * cx * mass,
        }
    }
    /// I·v = (I_o ω + h × v, m v − h × ω).
    pub fn mul_motion(&self, m: &MotionVec<T>) -> ForceVec<T> {
        ForceVec {
            ang: self.rot_inertia * m.ang + self.h.cross(&m.lin),
            lin: m.lin * self.mass - self.h.cross(&m.ang),
        }
    }
    /// As a general (articulated) inertia.
    pub fn to_art(&self) -> ArtInertia<T> {
        let hx = skew(&self.h);
        ArtInertia {
            a: self.rot_inertia,
            b: hx,
            c: Matrix3::identity() * self.mass,
        }
    }
}

/// A general symmetric 6×6 spatial inertia in blocks [[A, B], [Bᵀ, C]] (A, C symmetric), as the
/// articulated-body inertia of ABA or the composite inertia of CRBA.
#[derive(Clone, Copy, Debug)]
pub struct ArtInertia<T: Real> {
    pub a: Matrix3<T>,
    pub b: Matrix3<T>,
    pub c: Matrix3<T>,
}

impl<T: Real> ArtInertia<T> {
    pub fn zero() -> Self {
        Self {
            a: Matrix3::zeros(),
            b: Matrix3::zeros(),
            c: Matrix3::zeros(),
        }
    }
    /// I·m = (A ω + B v, Bᵀ ω + C v).
    pub fn mul_motion(&self, m: &MotionVec<T>) -> ForceVec<T> {
        ForceVec {
            ang: self.a * m.ang + self.b * m.lin,
            lin: self.b.tr_mul(&m.ang) + self.c * m.lin,
        }
    }
    /// I·(a, 0) = (A a, Bᵀ a): a pure rotation column (revolute joint).
    pub fn mul_angular(&self, a: &Vector3<T>) -> ForceVec<T> {
        ForceVec {
            ang: self.a * a,
            lin: self.b.tr_mul(a),
        }
    }
    /// I·(0, a) = (B a, C a): a pure translation column (prismatic joint).
    pub fn mul_linear(&self, a: &Vector3<T>) -> ForceVec<T> {
        ForceVec {
            ang: self.b * a,
            lin: self.c * a,
        }
    }
    /// Subtracts the symmetric rank-one update u·uᵀ / d where u is a spatial force.
    pub fn sub_outer(&mut self, u: &ForceVec<T>, d_inv: T) {
        let ua = u.ang * d_inv;
        let ul = u.lin * d_inv;
        self.a -= ua * u.ang.transpose();
        self.b -= ua * u.lin.transpose();
        self.c -= ul * u.lin.transpose();
    }
    /// Xᵀ · I · X: an inertia in B coordinates expressed in A coordinates (X: A→B).
    pub fn transform_to_parent(&self, x: &Xform<T>) -> ArtInertia<T> {
        // Rotate: A' = EᵀAE, B' = EᵀBE, C' = EᵀCE.
        let et = x.rot.transpose();
        let a = et * (self.a * x.rot);
        let b = et * (self.b * x.rot);
        let c = et * (self.c * x.rot);
        if x.pos == Vector3::zeros() {
            // Coincident origins (e.g. the bodies of a joint sequence): rotation only.
            return ArtInertia { a, b, c };
        }
        // Shift by T = [[1, 0], [−[r]×, 1]]: A'' = A − (B[r]× + (B[r]×)ᵀ) − [r]× C [r]×,
        // B'' = B + [r]× C, C'' = C.
        let rx = skew(&x.pos);
        let brx = b * rx;
        let rxc = rx * c;
        ArtInertia {
            a: a - brx - brx.transpose() - rxc * rx,
            b: b + rxc,
            c,
        }
    }
}

impl<T: Real> std::ops::AddAssign for ArtInertia<T> {
    fn add_assign(&mut self, o: Self) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }
}
