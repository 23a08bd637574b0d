// Stage `integrate`: time derivative of the state and the fixed-step update of positions.
// Mirrors src/reference/integrate.rs. Per-body functions take literal arguments from the schedule.

var<private> qdot: array<f32, MAX_NQ>;

// A prescribed joint's q, q_dot (and q_ddot) from its motion at time t.
fn set_prescribed_body(i: u32, qi: u32, vi: u32, t: f32, with_qdd: bool) {
    let b = BODIES[i];
    let code = b.drive.x;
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
    q[qi] = p;
    v[vi] = pd;
    if (with_qdd) { qdd[vi] = pdd; }
}

// q_dot from (q, v): free joint p_dot = R v_body, quat_dot = 1/2 quat (x) (0, w_body).
fn position_derivative_body(jt: u32, qi: u32, vi: u32, nv: u32) {
    if (jt == JOINT_FREE) {
        let quat = vec4<f32>(q[qi + 3u], q[qi + 4u], q[qi + 5u], q[qi + 6u]);
        let pd = quat_matrix(quat) * vec3<f32>(v[vi + 3u], v[vi + 4u], v[vi + 5u]);
        qdot[qi] = pd.x; qdot[qi + 1u] = pd.y; qdot[qi + 2u] = pd.z;
        let qd = quat_mul(quat, vec4<f32>(0.0, v[vi], v[vi + 1u], v[vi + 2u])) * 0.5;
        qdot[qi + 3u] = qd.x; qdot[qi + 4u] = qd.y; qdot[qi + 5u] = qd.z; qdot[qi + 6u] = qd.w;
    } else {
        for (var k = 0u; k < nv; k++) { qdot[qi + k] = v[vi + k]; }
    }
}

// q <- q (+) dt v with the new v; a free joint's orientation is rotated by exp(dt w_body).
fn integrate_positions_body(jt: u32, qi: u32, vi: u32, nv: u32, dt: f32) {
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
        for (var k = 0u; k < nv; k++) { q[qi + k] += v[vi + k] * dt; }
    }
}

fn normalize_quaternion_body(qi: u32) {
    let n = length(vec4<f32>(q[qi + 3u], q[qi + 4u], q[qi + 5u], q[qi + 6u]));
    for (var k = 3u; k < 7u; k++) { q[qi + k] /= n; }
}
