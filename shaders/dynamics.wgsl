// Stage `dynamics`: forward dynamics by the articulated-body algorithm, with the hybrid variant for
// prescribed joints (Featherstone 2008, Table 7.1 and section 9.2). Mirrors src/reference/dynamics.rs.
// Reads the kinematics stage's arrays and `tau`, `fext_*`; writes `qdd` (and `tau` of prescribed joints).

var<private> tau: array<f32, MAX_NV>;
var<private> qdd: array<f32, MAX_NV>;
// External force per body (world frame): force at the centre of mass, torque about it.
var<private> fext_force: array<vec3<f32>, MAX_BODIES>;
var<private> fext_torque: array<vec3<f32>, MAX_BODIES>;
var<private> dyn_c: array<Motion, MAX_BODIES>;
var<private> dyn_ia: array<ArtInertia, MAX_BODIES>;
var<private> dyn_pa: array<Force, MAX_BODIES>;
var<private> dyn_u: array<Force, MAX_BODIES>;        // U = IA S of a 1-DOF joint
var<private> dyn_dinv: array<f32, MAX_BODIES>;       // 1 / (S^T U)
var<private> dyn_ub: array<f32, MAX_BODIES>;         // tau - S^T pA
var<private> dyn_acc: array<Motion, MAX_BODIES>;
// Root joint with several DOFs (free, planar): U columns and the Cholesky factor of D.
var<private> root_u: array<Force, 6>;
var<private> root_l: array<f32, 36>;
var<private> root_ub: array<f32, 6>;

fn known_qdd(b: Body) -> bool {
    return b.drive.y == 0u || b.drive.x != MOTION_NONE;
}

// In-place Cholesky D = L L^T of the n x n matrix in root_l (row-major, stride 6).
fn root_cholesky(n: u32) {
    for (var j = 0u; j < n; j++) {
        var s = root_l[j * 6u + j];
        for (var k = 0u; k < j; k++) { s -= root_l[j * 6u + k] * root_l[j * 6u + k]; }
        let d = sqrt(s);
        root_l[j * 6u + j] = d;
        for (var i = j + 1u; i < n; i++) {
            var t = root_l[i * 6u + j];
            for (var k = 0u; k < j; k++) { t -= root_l[i * 6u + k] * root_l[j * 6u + k]; }
            root_l[i * 6u + j] = t / d;
        }
    }
}

// Solves L L^T x = rhs in place (n <= 6).
fn root_solve(n: u32, rhs: ptr<function, array<f32, 6>>) {
    for (var i = 0u; i < n; i++) {
        var s = (*rhs)[i];
        for (var k = 0u; k < i; k++) { s -= root_l[i * 6u + k] * (*rhs)[k]; }
        (*rhs)[i] = s / root_l[i * 6u + i];
    }
    for (var ii = 0u; ii < n; ii++) {
        let i = n - 1u - ii;
        var s = (*rhs)[i];
        for (var k = i + 1u; k < n; k++) { s -= root_l[k * 6u + i] * (*rhs)[k]; }
        (*rhs)[i] = s / root_l[i * 6u + i];
    }
}

fn dynamics() {
    let n = model.n_bodies;
    // Pass 1: c = v x_m (S qdot), IA = I, pA = v x* I v - f_ext (body coords about the origin).
    for (var i = 0u; i < n; i++) {
        let b = bodies[i];
        let vi = kin_vel[i];
        dyn_c[i] = cross_motion(vi, kin_vj[i]);
        dyn_ia[i] = rigid_to_art(b);
        let rt = transpose(kin_rot[i]);
        let fl = rt * fext_force[i];
        let fe = Force(rt * fext_torque[i] + cross(b.com, fl), fl);
        let bias = cross_force(vi, rigid_mul(b, vi));
        dyn_pa[i] = Force(bias.ang - fe.ang, bias.lin - fe.lin);
    }
    // Pass 2: leaves to root.
    for (var ii = 0u; ii < n; ii++) {
        let i = n - 1u - ii;
        let b = bodies[i];
        let p = body_parent(b);
        var ia_child: ArtInertia;
        var pa_child: Force;
        if (known_qdd(b)) {
            var a_known = dyn_c[i];
            for (var k = 0u; k < b.drive.y; k++) {
                a_known = motion_add(a_known, motion_scale(subspace(b, k), qdd[b.ids.w + k]));
            }
            ia_child = dyn_ia[i];
            pa_child = force_add(dyn_pa[i], art_mul(dyn_ia[i], a_known));
        } else if (b.drive.y == 1u) {
            let s = subspace(b, 0u);
            let u = art_mul(dyn_ia[i], s);
            let d_inv = 1.0 / motion_dot(s, u);
            let ub = tau[b.ids.w] - motion_dot(s, dyn_pa[i]);
            dyn_u[i] = u;
            dyn_dinv[i] = d_inv;
            dyn_ub[i] = ub;
            if (p < 0) { continue; }
            // Ia = IA - U U^T / D, pa = pA + Ia c + U u / D
            let ia = art_sub_outer(dyn_ia[i], u, d_inv);
            ia_child = ia;
            pa_child = force_add(force_add(dyn_pa[i], art_mul(ia, dyn_c[i])), force_scale(u, d_inv * ub));
        } else {
            // A root with several DOFs: D = S^T IA S, factored for pass 3. (Only roots have nv > 1.)
            let nv = b.drive.y;
            for (var k = 0u; k < nv; k++) {
                root_u[k] = art_mul(dyn_ia[i], subspace(b, k));
                root_ub[k] = tau[b.ids.w + k] - motion_dot(subspace(b, k), dyn_pa[i]);
                for (var l = 0u; l < nv; l++) {
                    root_l[l * 6u + k] = motion_dot(subspace(b, l), root_u[k]);
                }
            }
            root_cholesky(nv);
            continue;
        }
        if (p >= 0) {
            let x = kin_x[i];
            dyn_ia[p] = art_add(dyn_ia[p], art_to_parent(ia_child, x));
            dyn_pa[p] = force_add(dyn_pa[p], xform_inv_force(x, pa_child));
        }
    }
    // Pass 3: root to leaves.
    let a0 = Motion(vec3<f32>(0.0), -model.gravity);
    for (var i = 0u; i < n; i++) {
        let b = bodies[i];
        let p = body_parent(b);
        var a_parent = a0;
        if (p >= 0) { a_parent = dyn_acc[p]; }
        var a = motion_add(xform_motion(kin_x[i], a_parent), dyn_c[i]);
        if (known_qdd(b)) {
            for (var k = 0u; k < b.drive.y; k++) {
                a = motion_add(a, motion_scale(subspace(b, k), qdd[b.ids.w + k]));
            }
            // tau = S^T (IA a + pA): the joint force the prescribed motion takes.
            let f = force_add(art_mul(dyn_ia[i], a), dyn_pa[i]);
            for (var k = 0u; k < b.drive.y; k++) {
                tau[b.ids.w + k] = motion_dot(subspace(b, k), f);
            }
        } else if (b.drive.y == 1u) {
            let s = dyn_dinv[i] * (dyn_ub[i] - motion_dot(a, dyn_u[i]));
            qdd[b.ids.w] = s;
            a = motion_add(a, motion_scale(subspace(b, 0u), s));
        } else {
            let nv = b.drive.y;
            var rhs: array<f32, 6>;
            for (var k = 0u; k < nv; k++) { rhs[k] = root_ub[k] - motion_dot(a, root_u[k]); }
            root_solve(nv, &rhs);
            for (var k = 0u; k < nv; k++) {
                qdd[b.ids.w + k] = rhs[k];
                a = motion_add(a, motion_scale(subspace(b, k), rhs[k]));
            }
        }
        dyn_acc[i] = a;
    }
}
