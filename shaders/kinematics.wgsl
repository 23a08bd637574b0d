// Stage `kinematics`: joint transforms, body velocities and world poses from (q, v).
// Mirrors src/reference/kinematics.rs. Works on the invocation's private state arrays.

var<private> q: array<f32, MAX_NQ>;
var<private> v: array<f32, MAX_NV>;
var<private> kin_x: array<Xform, MAX_BODIES>;        // parent -> body
var<private> kin_vel: array<Motion, MAX_BODIES>;     // body spatial velocity, body coords
var<private> kin_vj: array<Motion, MAX_BODIES>;      // joint velocity S qdot
var<private> kin_rot: array<mat3x3<f32>, MAX_BODIES>; // body -> world
var<private> kin_pos: array<vec3<f32>, MAX_BODIES>;  // body origin, world, m

fn body_parent(b: Body) -> i32 { return i32(b.ids.x) - 1; }

// k-th column of the motion subspace S (body coordinates).
fn subspace(b: Body, k: u32) -> Motion {
    let jt = b.ids.y;
    if (jt == JOINT_REVOLUTE) { return Motion(b.axis0, vec3<f32>(0.0)); }
    if (jt == JOINT_PRISMATIC) { return Motion(vec3<f32>(0.0), b.axis0); }
    if (jt == JOINT_PLANAR) { return Motion(vec3<f32>(0.0), select(b.axis0, b.axis1, k == 1u)); }
    if (jt == JOINT_FREE) {
        var e = vec3<f32>(0.0);
        e[k % 3u] = 1.0;
        if (k < 3u) { return Motion(e, vec3<f32>(0.0)); }
        return Motion(vec3<f32>(0.0), e);
    }
    return motion_zero();
}

fn joint_velocity(b: Body) -> Motion {
    let jt = b.ids.y;
    let i = b.ids.w;
    if (jt == JOINT_REVOLUTE) { return Motion(b.axis0 * v[i], vec3<f32>(0.0)); }
    if (jt == JOINT_PRISMATIC) { return Motion(vec3<f32>(0.0), b.axis0 * v[i]); }
    if (jt == JOINT_PLANAR) { return Motion(vec3<f32>(0.0), b.axis0 * v[i] + b.axis1 * v[i + 1u]); }
    if (jt == JOINT_FREE) {
        return Motion(vec3<f32>(v[i], v[i + 1u], v[i + 2u]), vec3<f32>(v[i + 3u], v[i + 4u], v[i + 5u]));
    }
    return motion_zero();
}

// Child pose in the parent = origin . joint(q); the transform parent -> child uses rot^T.
fn joint_xform(b: Body) -> Xform {
    let jt = b.ids.y;
    let i = b.ids.z;
    var rot = b.origin_rot;
    var pos = b.origin_pos;
    if (jt == JOINT_REVOLUTE) {
        rot = b.origin_rot * axis_angle(b.axis0, q[i]);
    } else if (jt == JOINT_PRISMATIC) {
        pos = b.origin_pos + b.origin_rot * (b.axis0 * q[i]);
    } else if (jt == JOINT_PLANAR) {
        pos = b.origin_pos + b.origin_rot * (b.axis0 * q[i] + b.axis1 * q[i + 1u]);
    } else if (jt == JOINT_FREE) {
        rot = b.origin_rot * quat_matrix(vec4<f32>(q[i + 3u], q[i + 4u], q[i + 5u], q[i + 6u]));
        pos = b.origin_pos + b.origin_rot * vec3<f32>(q[i], q[i + 1u], q[i + 2u]);
    }
    return Xform(transpose(rot), pos);
}

fn kinematics() {
    for (var i = 0u; i < model.n_bodies; i++) {
        let b = bodies[i];
        let x = joint_xform(b);
        let vj = joint_velocity(b);
        let p = body_parent(b);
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
}
