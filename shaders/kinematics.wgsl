// Stage `kinematics`: joint transforms, body velocities and world poses from (q, v).
// Mirrors src/reference/kinematics.rs.
//
// Every per-body function takes the body's index, parent, coordinate offsets and joint type as
// arguments that the generated schedule (src/farm/gpu/schedule.rs) passes as literals: once
// inlined, every private-array index is a constant, which lets the compiler keep the arrays in
// registers (dynamic indexing of private arrays measured ~20x slower on llvmpipe).

var<private> q: array<f32, MAX_NQ>;
var<private> v: array<f32, MAX_NV>;
var<private> kin_x: array<Xform, MAX_BODIES>;        // parent -> body
var<private> kin_vel: array<Motion, MAX_BODIES>;     // body spatial velocity, body coords
var<private> kin_vj: array<Motion, MAX_BODIES>;      // joint velocity S qdot
var<private> kin_rot: array<mat3x3<f32>, MAX_BODIES>; // body -> world
var<private> kin_pos: array<vec3<f32>, MAX_BODIES>;  // body origin, world, m

// k-th column of the motion subspace S (body coordinates) of a joint of type jt.
fn subspace(b: Body, jt: u32, k: u32) -> Motion {
    if (jt == JOINT_REVOLUTE) { return Motion(b.axis0, vec3<f32>(0.0)); }
    if (jt == JOINT_PRISMATIC) { return Motion(vec3<f32>(0.0), b.axis0); }
    if (jt == JOINT_PLANAR) { return Motion(vec3<f32>(0.0), select(b.axis0, b.axis1, k == 1u)); }
    if (jt == JOINT_FREE) {
        let e = vec3<f32>(select(0.0, 1.0, k % 3u == 0u), select(0.0, 1.0, k % 3u == 1u), select(0.0, 1.0, k % 3u == 2u));
        if (k < 3u) { return Motion(e, vec3<f32>(0.0)); }
        return Motion(vec3<f32>(0.0), e);
    }
    return motion_zero();
}

// Joint velocity S qdot.
fn joint_velocity(b: Body, jt: u32, vi: u32) -> Motion {
    if (jt == JOINT_REVOLUTE) { return Motion(b.axis0 * v[vi], vec3<f32>(0.0)); }
    if (jt == JOINT_PRISMATIC) { return Motion(vec3<f32>(0.0), b.axis0 * v[vi]); }
    if (jt == JOINT_PLANAR) { return Motion(vec3<f32>(0.0), b.axis0 * v[vi] + b.axis1 * v[vi + 1u]); }
    if (jt == JOINT_FREE) {
        return Motion(vec3<f32>(v[vi], v[vi + 1u], v[vi + 2u]), vec3<f32>(v[vi + 3u], v[vi + 4u], v[vi + 5u]));
    }
    return motion_zero();
}

// Child pose in the parent = origin . joint(q); the transform parent -> child uses rot^T.
fn joint_xform(b: Body, jt: u32, qi: u32) -> Xform {
    var rot = b.origin_rot;
    var pos = b.origin_pos;
    if (jt == JOINT_REVOLUTE) {
        rot = b.origin_rot * axis_angle(b.axis0, q[qi]);
    } else if (jt == JOINT_PRISMATIC) {
        pos = b.origin_pos + b.origin_rot * (b.axis0 * q[qi]);
    } else if (jt == JOINT_PLANAR) {
        pos = b.origin_pos + b.origin_rot * (b.axis0 * q[qi] + b.axis1 * q[qi + 1u]);
    } else if (jt == JOINT_FREE) {
        rot = b.origin_rot * quat_matrix(vec4<f32>(q[qi + 3u], q[qi + 4u], q[qi + 5u], q[qi + 6u]));
        pos = b.origin_pos + b.origin_rot * vec3<f32>(q[qi], q[qi + 1u], q[qi + 2u]);
    }
    return Xform(transpose(rot), pos);
}

// v_i = X_i v_parent + S q_dot; world pose from the parent's (bodies in topological order).
fn kinematics_body(i: u32, p: i32, jt: u32, qi: u32, vi: u32) {
    let b = BODIES[i];
    let x = joint_xform(b, jt, qi);
    let vj = joint_velocity(b, jt, vi);
    var v_parent = motion_zero();
    var rot_p = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    var pos_p = vec3<f32>(0.0);
    if (p >= 0) {
        v_parent = kin_vel[p];
        rot_p = kin_rot[p];
        pos_p = kin_pos[p];
    }
    kin_vel[i] = motion_add(xform_motion(x, v_parent), vj);
    kin_vj[i] = vj;
    kin_rot[i] = rot_p * transpose(x.rot);
    kin_pos[i] = pos_p + rot_p * x.pos;
    kin_x[i] = x;
}
