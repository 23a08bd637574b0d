//! Stage `dynamics`: forward dynamics (Featherstone's articulated-body algorithm, with the hybrid
//! variant for prescribed joints), inverse dynamics (RNEA) and the joint-space mass matrix (CRBA).
//!
//! Equation of motion: M(q) q̈ + C(q, q̇) = τ, where τ is the total applied joint force (actuators
//! and damping) and C contains Coriolis, centrifugal, gravity and external-force terms.

use nalgebra::{DMatrix, Matrix6, Vector3, Vector6};

use super::Real;
use super::kinematics::{Kinematics, kinematics};
use super::mechanism::{JointType, Mechanism, real};
use super::spatial::{ArtInertia, ForceVec, MotionVec};

/// An external force on a body: a force through its centre of mass plus a torque, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyForce<T: Real> {
    /// Force, N, world frame, applied at the body's centre of mass.
    pub force: Vector3<T>,
    /// Torque about the body's centre of mass, N·m, world frame.
    pub torque: Vector3<T>,
}

impl<T: Real> BodyForce<T> {
    pub fn zero() -> Self {
        Self {
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        }
    }
}

/// Scratch memory for the reference algorithms, sized once per mechanism and reused.
#[derive(Clone, Debug)]
pub struct Workspace<T: Real> {
    pub kin: Kinematics<T>,
    /// Velocity-product acceleration c_i = v_i ×ₘ (S_i q̇_i).
    c: Vec<MotionVec<T>>,
    /// Articulated-body inertia.
    ia: Vec<ArtInertia<T>>,
    /// Articulated bias force.
    pa: Vec<ForceVec<T>>,
    /// U_i = IA_i S_i, one column per DOF.
    u_cols: Vec<[ForceVec<T>; 6]>,
    /// D_i⁻¹ = (S_iᵀ U_i)⁻¹ (top-left nv×nv block used).
    d_inv: Vec<Matrix6<T>>,
    /// u_i = τ_i − S_iᵀ pA_i.
    u_bias: Vec<Vector6<T>>,
    /// Spatial acceleration of each body (body coordinates; includes the −g base offset).
    acc: Vec<MotionVec<T>>,
    /// Spatial force transmitted across each joint (body coordinates).
    force: Vec<ForceVec<T>>,
}

impl<T: Real> Workspace<T> {
    pub fn new(mech: &Mechanism<T>) -> Self {
        let n = mech.bodies.len();
        Self {
            kin: Kinematics::new(n),
            c: vec![MotionVec::zero(); n],
            ia: vec![ArtInertia::zero(); n],
            pa: vec![ForceVec::zero(); n],
            u_cols: vec![[ForceVec::zero(); 6]; n],
            d_inv: vec![Matrix6::zeros(); n],
            u_bias: vec![Vector6::zeros(); n],
            acc: vec![MotionVec::zero(); n],
            force: vec![ForceVec::zero(); n],
        }
    }
}

/// The spatial acceleration given to the world: (0, −g), so that gravity acts on every body
/// (Featherstone's fictitious base acceleration).
fn base_acc<T: Real>(mech: &Mechanism<T>) -> MotionVec<T> {
    MotionVec::new(Vector3::zeros(), -mech.gravity)
}

/// A world-frame [`BodyForce`] as a spatial force in body coordinates about the body origin:
/// f_b = Rᵀ f, n_b = Rᵀ n + c × f_b.
fn body_force<T: Real>(
    mech: &Mechanism<T>,
    kin: &Kinematics<T>,
    i: usize,
    f: &BodyForce<T>,
) -> ForceVec<T> {
    let rot = &kin.world_rot[i];
    let lin = rot.tr_mul(&f.force);
    ForceVec::new(rot.tr_mul(&f.torque) + mech.bodies[i].com.cross(&lin), lin)
}

/// Forward dynamics q̈ = ABA(q, q̇, τ, f_ext): every joint responds to its τ (prescriptions ignored).
/// `fext` is empty or holds one entry per body.
pub fn forward_dynamics<T: Real>(
    mech: &Mechanism<T>,
    ws: &mut Workspace<T>,
    q: &[T],
    v: &[T],
    tau: &[T],
    fext: &[BodyForce<T>],
    qdd: &mut [T],
) {
    kinematics(mech, &mut ws.kin, q, v);
    articulated_body(mech, ws, tau, fext, qdd, None);
}

/// [`forward_dynamics`] on the kinematics already in `ws.kin`.
pub fn forward_dynamics_from_kinematics<T: Real>(
    mech: &Mechanism<T>,
    ws: &mut Workspace<T>,
    tau: &[T],
    fext: &[BodyForce<T>],
    qdd: &mut [T],
) {
    articulated_body(mech, ws, tau, fext, qdd, None);
}

/// Hybrid dynamics after Featherstone §9.2. For prescribed joints `qdd` holds the given q̈ on entry
/// and `tau_prescribed` receives (at their DOFs only) the joint force that produces it; for all
/// other joints `tau` is given and `qdd` receives the response. The root responds to both.
/// Requires [`kinematics`] of (q, v) in `ws.kin` first.
pub fn hybrid_dynamics_from_kinematics<T: Real>(
    mech: &Mechanism<T>,
    ws: &mut Workspace<T>,
    tau: &[T],
    fext: &[BodyForce<T>],
    qdd: &mut [T],
    tau_prescribed: &mut [T],
) {
    articulated_body(mech, ws, tau, fext, qdd, Some(tau_prescribed));
}

/// [`hybrid_dynamics_from_kinematics`] preceded by the kinematics of (q, v).
pub fn hybrid_dynamics<T: Real>(
    mech: &Mechanism<T>,
    ws: &mut Workspace<T>,
    q: &[T],
    v: &[T],
    tau: &[T],
    fext: &[BodyForce<T>],
    qdd: &mut [T],
    tau_prescribed: &mut [T],
) {
    kinematics(mech, &mut ws.kin, q, v);
    articulated_body(mech, ws, tau, fext, qdd, Some(tau_prescribed));
}

/// The three passes of ABA on the kinematics already in `ws.kin`. With `tau_prescribed` (hybrid
/// dynamics), joints with a prescribed motion pass their whole articulated inertia to the parent,
/// as fixed joints always do.
fn articulated_body<T: Real>(
    mech: &Mechanism<T>,
    ws: &mut Workspace<T>,
    tau: &[T],
    fext: &[BodyForce<T>],
    qdd: &mut [T],
    mut tau_prescribed: Option<&mut [T]>,
) {
    let hybrid = tau_prescribed.is_some();
    let n = mech.bodies.len();
    // Pass 1: c_i, IA_i = I_i, pA_i = v_i ×* I_i v_i − f_ext,i.
    for i in 0..n {
        let b = &mech.bodies[i];
        let vi = ws.kin.vel[i];
        ws.c[i] = vi.cross_motion(&ws.kin.joint_vel[i]);
        ws.ia[i] = b.inertia_art;
        ws.pa[i] = vi.cross_force(&b.inertia.mul_motion(&vi));
        if !fext.is_empty() {
            ws.pa[i] -= body_force(mech, &ws.kin, i, &fext[i]);
        }
    }
    // Pass 2 (leaves to root): articulated inertias and bias forces.
    for i in (0..n).rev() {
        let b = &mech.bodies[i];
        let known_qdd = b.nv == 0 || (hybrid && b.motion.is_some());
        let (ia_child, pa_child);
        if known_qdd {
            // q̈_i known: the whole articulated inertia is rigidly transmitted.
            let mut a_known = ws.c[i];
            for k in 0..b.nv {
                a_known += b.subspace(k).scale(qdd[b.v_index + k]);
            }
            ia_child = ws.ia[i];
            pa_child = ws.pa[i] + ws.ia[i].mul_motion(&a_known);
        } else if let JointType::Revolute(axis) | JointType::Prismatic(axis) = b.joint {
            // 1-DOF fast path: U = IA S, D = Sᵀ U, u = τ − Sᵀ pA.
            let (u, d, sp) = match b.joint {
                JointType::Revolute(_) => {
                    let u = ws.ia[i].mul_angular(&axis);
                    (u, axis.dot(&u.ang), axis.dot(&ws.pa[i].ang))
                }
                _ => {
                    let u = ws.ia[i].mul_linear(&axis);
                    (u, axis.dot(&u.lin), axis.dot(&ws.pa[i].lin))
                }
            };
            let dinv = T::one() / d;
            let ub = tau[b.v_index] - sp;
            ws.u_cols[i][0] = u;
            ws.d_inv[i][(0, 0)] = dinv;
            ws.u_bias[i][0] = ub;
            if b.parent.is_none() {
                continue;
            }
            // Ia = IA − U Uᵀ / D, pa = pA + Ia c + U u / D.
            let mut ia = ws.ia[i];
            ia.sub_outer(&u, dinv);
            pa_child = ws.pa[i] + ia.mul_motion(&ws.c[i]) + u.scale(dinv * ub);
            ia_child = ia;
        } else {
            let nv = b.nv;
            let mut d = Matrix6::<T>::identity();
            for k in 0..nv {
                let uk = ws.ia[i].mul_motion(&b.subspace(k));
                ws.u_cols[i][k] = uk;
                ws.u_bias[i][k] = tau[b.v_index + k] - b.subspace(k).dot(&ws.pa[i]);
                for l in 0..nv {
                    d[(l, k)] = b.subspace(l).dot(&uk);
                }
            }
            // A singular D means a joint without inertia to move; NaNs mark the state diverged.
            ws.d_inv[i] = d
                .try_inverse()
                .unwrap_or_else(|| Matrix6::from_element(real::<T>(f64::NAN)));
            if b.parent.is_none() {
                continue;
            }
            // Ia = IA − U D⁻¹ Uᵀ, pa = pA + Ia c + U D⁻¹ u.
            let mut ia = ws.ia[i];
            let mut pa = ws.pa[i];
            let cols = ws.u_cols[i];
            for k in 0..nv {
                for l in 0..nv {
                    let s = ws.d_inv[i][(k, l)];
                    let ul = cols[l].scale(s);
                    ia.a -= cols[k].ang * ul.ang.transpose();
                    ia.b -= cols[k].ang * ul.lin.transpose();
                    ia.c -= cols[k].lin * ul.lin.transpose();
                }
            }
            pa += ia.mul_motion(&ws.c[i]);
            for k in 0..nv {
                let mut w = T::zero();
                for l in 0..nv {
                    w += ws.d_inv[i][(k, l)] * ws.u_bias[i][l];
                }
                pa += cols[k].scale(w);
            }
            ia_child = ia;
            pa_child = pa;
        }
        if let Some(p) = b.parent {
            let x = &ws.kin.xform[i];
            let ia_p = ia_child.transform_to_parent(x);
            ws.ia[p] += ia_p;
            ws.pa[p] += x.inv_apply_force(&pa_child);
        }
    }
    // Pass 3 (root to leaves): accelerations.
    let a0 = base_acc(mech);
    for i in 0..n {
        let b = &mech.bodies[i];
        let a_parent = match b.parent {
            Some(p) => ws.acc[p],
            None => a0,
        };
        let mut a = ws.kin.xform[i].apply_motion(&a_parent) + ws.c[i];
        let known_qdd = b.nv == 0 || (hybrid && b.motion.is_some());
        if known_qdd {
            for k in 0..b.nv {
                a += b.subspace(k).scale(qdd[b.v_index + k]);
            }
            // τ_i = S_iᵀ (IA_i a_i + pA_i): the joint force that the prescribed motion takes.
            if let Some(out) = tau_prescribed.as_deref_mut() {
                let f = ws.ia[i].mul_motion(&a) + ws.pa[i];
                for k in 0..b.nv {
                    out[b.v_index + k] = b.subspace(k).dot(&f);
                }
            }
        } else if let JointType::Revolute(axis) | JointType::Prismatic(axis) = b.joint {
            // 1-DOF: q̈ = (u − Uᵀ a') / D, a = a' + S q̈.
            let s = ws.d_inv[i][(0, 0)] * (ws.u_bias[i][0] - a.dot(&ws.u_cols[i][0]));
            qdd[b.v_index] = s;
            match b.joint {
                JointType::Revolute(_) => a.ang += axis * s,
                _ => a.lin += axis * s,
            }
        } else {
            let nv = b.nv;
            // q̈ = D⁻¹ (u − Uᵀ a').
            let mut rhs = Vector6::<T>::zeros();
            for k in 0..nv {
                rhs[k] = ws.u_bias[i][k] - a.dot(&ws.u_cols[i][k]);
            }
            for k in 0..nv {
                let mut s = T::zero();
                for l in 0..nv {
                    s += ws.d_inv[i][(k, l)] * rhs[l];
                }
                qdd[b.v_index + k] = s;
                a += b.subspace(k).scale(s);
            }
        }
        ws.acc[i] = a;
    }
}

/// Inverse dynamics τ = RNEA(q, q̇, q̈, f_ext) = M(q) q̈ + C(q, q̇) (recursive Newton–Euler).
pub fn inverse_dynamics<T: Real>(
    mech: &Mechanism<T>,
    ws: &mut Workspace<T>,
    q: &[T],
    v: &[T],
    qdd: &[T],
    fext: &[BodyForce<T>],
    tau: &mut [T],
) {
    kinematics(mech, &mut ws.kin, q, v);
    let n = mech.bodies.len();
    let a0 = base_acc(mech);
    // Forward: a_i = X_i a_parent + S q̈ + v_i ×ₘ S q̇; f_i = I a_i + v_i ×* I v_i − f_ext.
    for i in 0..n {
        let b = &mech.bodies[i];
        let a_parent = match b.parent {
            Some(p) => ws.acc[p],
            None => a0,
        };
        let vi = ws.kin.vel[i];
        let mut a = ws.kin.xform[i].apply_motion(&a_parent) + vi.cross_motion(&ws.kin.joint_vel[i]);
        for k in 0..b.nv {
            a += b.subspace(k).scale(qdd[b.v_index + k]);
        }
        ws.acc[i] = a;
        let mut f = b.inertia.mul_motion(&a) + vi.cross_force(&b.inertia.mul_motion(&vi));
        if !fext.is_empty() {
            f -= body_force(mech, &ws.kin, i, &fext[i]);
        }
        ws.force[i] = f;
    }
    // Backward: τ_i = S_iᵀ f_i, f_parent += X_iᵀ f_i.
    for i in (0..n).rev() {
        let b = &mech.bodies[i];
        let f = ws.force[i];
        for k in 0..b.nv {
            tau[b.v_index + k] = b.subspace(k).dot(&f);
        }
        if let Some(p) = b.parent {
            let fp = ws.kin.xform[i].inv_apply_force(&f);
            ws.force[p] += fp;
        }
    }
}

/// Joint-space mass matrix M(q) by the composite-rigid-body algorithm.
pub fn mass_matrix<T: Real>(mech: &Mechanism<T>, ws: &mut Workspace<T>, q: &[T]) -> DMatrix<T> {
    let n = mech.bodies.len();
    for (i, b) in mech.bodies.iter().enumerate() {
        ws.kin.xform[i] = b.xform(q);
        ws.ia[i] = b.inertia_art;
    }
    // Composite inertias: Ic_parent += X_iᵀ Ic_i X_i (leaves first).
    for i in (0..n).rev() {
        if let Some(p) = mech.bodies[i].parent {
            let ic = ws.ia[i].transform_to_parent(&ws.kin.xform[i]);
            ws.ia[p] += ic;
        }
    }
    let mut m = DMatrix::<T>::zeros(mech.nv, mech.nv);
    for i in 0..n {
        let b = &mech.bodies[i];
        for k in 0..b.nv {
            let row = b.v_index + k;
            // F = Ic_i S_ik, carried up the chain of ancestors: H_row,col = Fᵀ S_j.
            let mut f = ws.ia[i].mul_motion(&b.subspace(k));
            for l in 0..b.nv {
                m[(row, b.v_index + l)] = b.subspace(l).dot(&f);
            }
            let mut j = i;
            while let Some(p) = mech.bodies[j].parent {
                f = ws.kin.xform[j].inv_apply_force(&f);
                j = p;
                let bj = &mech.bodies[j];
                for l in 0..bj.nv {
                    let col = bj.v_index + l;
                    let h = bj.subspace(l).dot(&f);
                    m[(row, col)] = h;
                    m[(col, row)] = h;
                }
            }
        }
    }
    m
}
