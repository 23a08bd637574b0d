// Stage `integrate`: time derivative of the state and the fixed-step schemes (semi-implicit Euler,
// RK4). Mirrors src/reference/integrate.rs.

var<private> qdot: array<f32, MAX_NQ>;

// Prescribed joints: q, qdot (and qdd) from their motion at time t.
fn set_prescribed(t: f32, with_qdd: bool) {
    for (var i = 0u; i < model.n_bodies; i++) {
        let b = bodies[i];
        let code = b.drive.x;
        if (code == MOTION_NONE) { continue; }
        let m = b.motion;
        let w = 6.283185307179586 * m.y;
        let ph = w * t + m.z;
        var p = m.w;
        var pd = 0.0;
        var pdd = 0.0;
        if (code == MOTION_SINE || (code == MOTION_HALF_SINE && sin(ph) > 0.0)) {
            p = m.x * sin(ph) + m.w;
            pd = m.x * w * cos(ph);
            pdd = -m.x * w * w * sin(ph);
        }
        q[b.ids.z] = p;
        v[b.ids.w] = pd;
        if (with_qdd) { qdd[b.ids.w] = pdd; }
    }
}

// qdot from (q, v): free joint pdot = R v_body, quat_dot = 1/2 quat (x) (0, w_body).
fn position_derivative() {
    for (var i = 0u; i < model.n_bodies; i++) {
        let b = bodies[i];
        let jt = b.ids.y;
        let qi = b.ids.z;
        let vi = b.ids.w;
        if (jt == JOINT_FREE) {
            let quat = vec4<f32>(q[qi + 3u], q[qi + 4u], q[qi + 5u], q[qi + 6u]);
            let pd = quat_matrix(quat) * vec3<f32>(v[vi + 3u], v[vi + 4u], v[vi + 5u]);
            qdot[qi] = pd.x; qdot[qi + 1u] = pd.y; qdot[qi + 2u] = pd.z;
            let qd = quat_mul(quat, vec4<f32>(0.0, v[vi], v[vi + 1u], v[vi + 2u])) * 0.5;
            qdot[qi + 3u] = qd.x; qdot[qi + 4u] = qd.y; qdot[qi + 5u] = qd.z; qdot[qi + 6u] = qd.w;
        } else {
            for (var k = 0u; k < b.drive.y; k++) { qdot[qi + k] = v[vi + k]; }
        }
    }
}

// q <- q (+) dt v with the new v; a free joint's orientation is rotated by exp(dt w_body).
fn integrate_positions(dt: f32) {
    for (var i = 0u; i < model.n_bodies; i++) {
        let b = bodies[i];
        let jt = b.ids.y;
        let qi = b.ids.z;
        let vi = b.ids.w;
        if (jt == JOINT_FREE) {
            let quat = vec4<f32>(q[qi + 3u], q[qi + 4u], q[qi + 5u], q[qi + 6u]);
            let dp = quat_matrix(quat) * vec3<f32>(v[vi + 3u], v[vi + 4u], v[vi + 5u]) * dt;
            q[qi] += dp.x; q[qi + 1u] += dp.y; q[qi + 2u] += dp.z;
            let w = vec3<f32>(v[vi], v[vi + 1u], v[vi + 2u]) * dt;
            let angle = length(w);
            var r = vec4<f32>(1.0, 0.0, 0.0, 0.0);
            if (angle > 0.0) {
                let axis = w / angle;
                r = vec4<f32>(cos(0.5 * angle), axis * sin(0.5 * angle));
            }
            var qn = quat_mul(quat, r);
            qn = qn / length(qn);
            q[qi + 3u] = qn.x; q[qi + 4u] = qn.y; q[qi + 5u] = qn.z; q[qi + 6u] = qn.w;
        } else {
            for (var k = 0u; k < b.drive.y; k++) { q[qi + k] += v[vi + k] * dt; }
        }
    }
}

fn normalize_quaternions() {
    for (var i = 0u; i < model.n_bodies; i++) {
        let b = bodies[i];
        if (b.ids.y != JOINT_FREE) { continue; }
        let qi = b.ids.z + 3u;
        let n = length(vec4<f32>(q[qi], q[qi + 1u], q[qi + 2u], q[qi + 3u]));
        for (var k = 0u; k < 4u; k++) { q[qi + k] /= n; }
    }
}
