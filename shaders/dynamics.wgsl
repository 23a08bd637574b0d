// Stage `dynamics`: forward dynamics by the articulated-body algorithm, with the hybrid variant for
// prescribed joints (Featherstone 2008, Table 7.1 and section 9.2). Mirrors src/reference/dynamics.rs.
// Reads the kinematics stage's arrays and `tau`, `fext_*`; writes `qdd` (and `tau` of prescribed
// joints). The generated schedule calls the three passes body by body with literal arguments;
// `known` is true for joints whose q_ddot is given (prescribed or fixed).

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

// Pass 1: c = v x_m (S qdot), IA = I, pA = v x* I v - f_ext (body coords about the origin).
fn dynamics_pass1_body(i: u32) {
    let b = BODIES[i];
    let vi = kin_vel[i];
    dyn_c[i] = cross_motion(vi, kin_vj[i]);
    dyn_ia[i] = rigid_to_art(b);
    let rt = transpose(kin_rot[i]);
    let fl = rt * fext_force[i];
    let fe = Force(rt * fext_torque[i] + cross(b.com, fl), fl);
    let bias = cross_force(vi, rigid_mul(b, vi));
    dyn_pa[i] = Force(bias.ang - fe.ang, bias.lin - fe.lin);
}

// Pass 2 (called leaves first): articulated inertia and bias force handed to the parent.
fn dynamics_pass2_body(i: u32, p: i32, jt: u32, vi: u32, nv: u32, known: bool) {
    let b = BODIES[i];
    var ia_child: ArtInertia;
    var pa_child: Force;
    if (known) {
        // q_ddot given: the whole articulated inertia is rigidly transmitted.
        var a_known = dyn_c[i];
        for (var k = 0u; k < nv; k++) {
            a_known = motion_add(a_known, motion_scale(subspace(b, jt, k), qdd[vi + k]));
        }
        ia_child = dyn_ia[i];
        pa_child = force_add(dyn_pa[i], art_mul(dyn_ia[i], a_known));
    } else if (nv == 1u) {
        let s = subspace(b, jt, 0u);
        let u = art_mul(dyn_ia[i], s);
        let d_inv = 1.0 / motion_dot(s, u);
        let ub = tau[vi] - motion_dot(s, dyn_pa[i]);
        dyn_u[i] = u;
        dyn_dinv[i] = d_inv;
        dyn_ub[i] = ub;
        if (p < 0) { return; }
        // Ia = IA - U U^T / D, pa = pA + Ia c + U u / D
        let ia = art_sub_outer(dyn_ia[i], u, d_inv);
        ia_child = ia;
        pa_child = force_add(force_add(dyn_pa[i], art_mul(ia, dyn_c[i])), force_scale(u, d_inv * ub));
    } else {
        // A root with several DOFs (free, planar; only roots have nv > 1): D = S^T IA S, factored.
        for (var k = 0u; k < nv; k++) {
            root_u[k] = art_mul(dyn_ia[i], subspace(b, jt, k));
            root_ub[k] = tau[vi + k] - motion_dot(subspace(b, jt, k), dyn_pa[i]);
            for (var l = 0u; l < nv; l++) {
                root_l[l * 6u + k] = motion_dot(subspace(b, jt, l), root_u[k]);
            }
        }
        root_cholesky(nv);
        return;
    }
    if (p >= 0) {
        let x = kin_x[i];
        dyn_ia[p] = art_add(dyn_ia[p], art_to_parent(ia_child, x));
        dyn_pa[p] = force_add(dyn_pa[p], xform_inv_force(x, pa_child));
    }
}

// Pass 3 (called root first): accelerations, q_ddot of responding joints, tau of prescribed ones.
fn dynamics_pass3_body(i: u32, p: i32, jt: u32, vi: u32, nv: u32, known: bool) {
    let b = BODIES[i];
    var a_parent = Motion(vec3<f32>(0.0), -model.gravity);
    if (p >= 0) { a_parent = dyn_acc[p]; }
    var a = motion_add(xform_motion(kin_x[i], a_parent), dyn_c[i]);
    if (known) {
        for (var k = 0u; k < nv; k++) {
            a = motion_add(a, motion_scale(subspace(b, jt, k), qdd[vi + k]));
        }
        // tau = S^T (IA a + pA): the joint force the prescribed motion takes.
        let f = force_add(art_mul(dyn_ia[i], a), dyn_pa[i]);
        for (var k = 0u; k < nv; k++) {
            tau[vi + k] = motion_dot(subspace(b, jt, k), f);
        }
    } else if (nv == 1u) {
        let s = dyn_dinv[i] * (dyn_ub[i] - motion_dot(a, dyn_u[i]));
        qdd[vi] = s;
        a = motion_add(a, motion_scale(subspace(b, jt, 0u), s));
    } else {
        var rhs: array<f32, 6>;
        for (var k = 0u; k < nv; k++) { rhs[k] = root_ub[k] - motion_dot(a, root_u[k]); }
        root_solve(nv, &rhs);
        for (var k = 0u; k < nv; k++) {
            qdd[vi + k] = rhs[k];
            a = motion_add(a, motion_scale(subspace(b, jt, k), rhs[k]));
        }
    }
    dyn_acc[i] = a;
}
