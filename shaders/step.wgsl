// The batch step: one candidate per invocation, `params.steps` steps per dispatch. The step is the
// ordered list of stages: set_prescribed -> kinematics -> forces -> dynamics -> integrate.

@group(0) @binding(7) var<storage, read_write> probe_out: array<f32>;

var<private> q0: array<f32, MAX_NQ>;
var<private> v0: array<f32, MAX_NV>;
var<private> acc_q: array<f32, MAX_NQ>;
var<private> acc_v: array<f32, MAX_NV>;
var<private> cand: u32;

// Stage `forces`: joint forces from outside (tau_in) minus viscous damping; no external forces yet.
fn forces() {
    for (var i = 0u; i < model.n_bodies; i++) {
        let b = bodies[i];
        for (var k = 0u; k < b.drive.y; k++) {
            let d = b.ids.w + k;
            tau[d] = tau_in[cand * MAX_NV + d] - b.damping * v[d];
        }
        fext_force[i] = vec3<f32>(0.0);
        fext_torque[i] = vec3<f32>(0.0);
    }
}

fn derivative(t: f32) {
    set_prescribed(t, true);
    kinematics();
    forces();
    dynamics();
    position_derivative();
}

fn is_bad(x: f32) -> bool {
    // Non-finite (exponent all ones) or beyond any physical bound of a flyer's state.
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u || abs(x) > 1.0e6;
}

fn state_is_bad() -> bool {
    for (var i = 0u; i < model.nq; i++) { if (is_bad(q[i])) { return true; } }
    for (var i = 0u; i < model.nv; i++) { if (is_bad(v[i])) { return true; } }
    return false;
}

fn step_euler(t: f32, dt: f32) {
    derivative(t);
    for (var i = 0u; i < model.nv; i++) { v[i] += qdd[i] * dt; }
    integrate_positions(dt);
}

fn step_rk4(t: f32, dt: f32) {
    for (var i = 0u; i < model.nq; i++) { q0[i] = q[i]; acc_q[i] = 0.0; }
    for (var i = 0u; i < model.nv; i++) { v0[i] = v[i]; acc_v[i] = 0.0; }
    let stage_t = array<f32, 4>(t, t + 0.5 * dt, t + 0.5 * dt, t + dt);
    let stage_h = array<f32, 4>(0.5 * dt, 0.5 * dt, dt, 0.0);
    let weight = array<f32, 4>(1.0, 2.0, 2.0, 1.0);
    for (var k = 0u; k < 4u; k++) {
        derivative(stage_t[k]);
        // acc += w_k k_k; next stage state x0 + h_k k_k
        for (var i = 0u; i < model.nq; i++) {
            acc_q[i] += weight[k] * qdot[i];
            q[i] = q0[i] + stage_h[k] * qdot[i];
        }
        for (var i = 0u; i < model.nv; i++) {
            acc_v[i] += weight[k] * qdd[i];
            v[i] = v0[i] + stage_h[k] * qdd[i];
        }
    }
    for (var i = 0u; i < model.nq; i++) { q[i] = q0[i] + acc_q[i] * (dt / 6.0); }
    for (var i = 0u; i < model.nv; i++) { v[i] = v0[i] + acc_v[i] * (dt / 6.0); }
    normalize_quaternions();
}

fn load_state() {
    for (var i = 0u; i < model.nq; i++) { q[i] = state_q[cand * MAX_NQ + i]; }
    for (var i = 0u; i < model.nv; i++) { v[i] = state_v[cand * MAX_NV + i]; }
}

fn store_state() {
    for (var i = 0u; i < model.nq; i++) { state_q[cand * MAX_NQ + i] = q[i]; }
    for (var i = 0u; i < model.nv; i++) { state_v[cand * MAX_NV + i] = v[i]; }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn step_batch(@builtin(global_invocation_id) gid: vec3<u32>) {
    cand = gid.x;
    if (cand >= params.n_candidates) { return; }
    if (status[cand] != STATUS_OK) { return; }
    load_state();
    for (var s = 0u; s < params.steps; s++) {
        let t = params.t0 + f32(params.step0 + s) * params.dt;
        if (params.integrator == 0u) { step_euler(t, params.dt); } else { step_rk4(t, params.dt); }
        set_prescribed(t + params.dt, false);
        if (state_is_bad()) {
            // Contained: the candidate stops here, marked; its neighbours are unaffected.
            status[cand] = STATUS_DIVERGED;
            break;
        }
    }
    store_state();
}

// Probe of the kinematics and dynamics stages at the stored state (parity tests): writes, per
// candidate, qdd (MAX_NV), then per body world position (3) and world rotation (9, column-major).
@compute @workgroup_size(WORKGROUP_SIZE)
fn probe_dynamics(@builtin(global_invocation_id) gid: vec3<u32>) {
    cand = gid.x;
    if (cand >= params.n_candidates) { return; }
    load_state();
    derivative(params.t0);
    let stride = MAX_NV + MAX_BODIES * 12u;
    let base = cand * stride;
    for (var i = 0u; i < MAX_NV; i++) { probe_out[base + i] = select(0.0, qdd[i], i < model.nv); }
    for (var i = 0u; i < model.n_bodies; i++) {
        let o = base + MAX_NV + i * 12u;
        probe_out[o] = kin_pos[i].x; probe_out[o + 1u] = kin_pos[i].y; probe_out[o + 2u] = kin_pos[i].z;
        for (var c = 0u; c < 3u; c++) {
            for (var r = 0u; r < 3u; r++) { probe_out[o + 3u + c * 3u + r] = kin_rot[i][c][r]; }
        }
    }
}
